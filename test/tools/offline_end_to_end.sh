#!/usr/bin/env bash
# clic_offline on a short simulated bag: the output contract, the APE, and clear errors for a bad
# config, a config typo and a bag without the configured topics.
# Usage: offline_end_to_end.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -u
src=$1 build=$2 work=$3
export CLIC_BUILD_DIR="$build"
fail() { echo "FAIL: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
bash "$src/scripts/simulate" --layout viral --scene hall --motion drone --duration 8 --no-camera --seed 4 \
  --out "$work/seq" > "$work/sim.log" 2>&1 || fail "simulate: $(tail -3 "$work/sim.log")"
offline="$build/devel/lib/clic/clic_offline"
"$offline" --config "$src/config/viral/clio.yaml" --bag "$work/seq/sequence.bag" --out "$work/out" \
  --set map.keyscan_distnace=0.5 > "$work/run.log" 2>&1 || fail "clic_offline failed: $(tail -5 "$work/run.log")"
for f in trajectory.tum timing.json config_used.yaml; do [ -s "$work/out/$f" ] || fail "missing $f"; done
grep -q "unknown key 'map.keyscan_distnace'" "$work/run.log" || fail "the typo in --set was not warned about"
grep -q '"real_time_factor"' "$work/out/timing.json" || fail "timing.json lacks the real-time factor"
grep -q "knot_dt: 0.03" "$work/out/config_used.yaml" || fail "config_used.yaml lacks the effective knot_dt"
# The effective config goes to config_used.yaml; the console has it only with --verbose.
grep -q "effective config" "$work/run.log" && fail "the effective config was printed without --verbose"
grep -q "config_used.yaml (--verbose prints them)" "$work/run.log" || fail "no line saying where the effective config is"
# A bag too short to initialize (0.3 s; the static window is 0.5 s): exit 3, and why.
"$offline" --config "$src/config/viral/clio.yaml" --bag "$work/seq/sequence.bag" --out "$work/short" --duration 0.3 \
  > "$work/short.log" 2>&1
rc=$?
[ "$rc" = 3 ] || fail "a bag too short to initialize exited with $rc (expected 3)"
grep -q "no trajectory: the IMU initialization did not complete: the IMU samples span 0.2.* s; the static initialization needs 0.5 s" \
  "$work/short.log" || fail "no reason given for the missing trajectory: $(tail -3 "$work/short.log")"
rmse=$(bash "$src/scripts/evaluate" "$work/out/trajectory.tum" "$work/seq/ground_truth.tum" | awk '/translation rmse/ {print $3}')
echo "APE RMSE $rmse m"
# Measured: 3.8 mm on this 8 s sequence; bound 10 mm.
awk -v r="$rmse" 'BEGIN { exit !(r != "" && r < 0.010) }' || fail "APE RMSE $rmse m >= 0.010 m"
# A missing required key, a wrong stamp convention, a bag without the topics.
sed -e 's/^  gyro_noise:.*//' -e "s#^base: \.\./#base: $src/config/#" "$src/config/viral/clio.yaml" > "$work/bad.yaml"
"$offline" --config "$work/bad.yaml" --bag "$work/seq/sequence.bag" --out "$work/bad" > "$work/bad.log" 2>&1 && fail "a missing key was accepted"
grep -q "missing required key 'imu.gyro_noise'" "$work/bad.log" || fail "no clear message for the missing key: $(cat "$work/bad.log")"
"$offline" --config "$src/config/lvi/clio.yaml" --bag "$work/seq/sequence.bag" --out "$work/bad2" > "$work/bad2.log" 2>&1 && fail "a bag without the topics was accepted"
grep -q "has no messages on: /imu_raw /points_raw (it has: " "$work/bad2.log" || fail "no clear message for missing topics: $(cat "$work/bad2.log")"
"$offline" --config "$src/config/viral/clio.yaml" --bag "$work/seq/sequence.bag" --out "$work/bad3" --set lidars.0.stamp=end > "$work/bad3.log" 2>&1 && fail "a bad stamp convention was accepted"
grep -q "lidars.0.stamp = end is not allowed: it must be one of: scan_start, scan_end" "$work/bad3.log" || fail "no clear message for the stamp convention"
# Nothing lost on Ctrl-C or a kill: SIGINT / SIGTERM mid-run (once trajectory.tum, written as
# windows become final, has 100 poses) still write timing.json, map.pcd and config_used.yaml.
full=$(grep -vc '^#' "$work/out/trajectory.tum")
for sig in INT TERM; do
  "$offline" --config "$src/config/viral/clio.yaml" --bag "$work/seq/sequence.bag" --out "$work/sig$sig" > "$work/sig$sig.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 500); do
    n=$(grep -vc '^#' "$work/sig$sig/trajectory.tum" 2>/dev/null || true)
    [ "${n:-0}" -ge 100 ] && break
    sleep 0.01
  done
  kill -$sig $pid 2>/dev/null
  wait $pid || fail "clic_offline exited with $? on SIG$sig: $(tail -3 "$work/sig$sig.log")"
  grep -q "interrupted: writing the results so far" "$work/sig$sig.log" || fail "SIG$sig came too late (the run had finished) or was not handled"
  for f in trajectory.tum timing.json config_used.yaml map.pcd; do [ -s "$work/sig$sig/$f" ] || fail "SIG$sig: missing $f"; done
  n=$(grep -vc '^#' "$work/sig$sig/trajectory.tum")
  [ "$n" -ge 100 ] && [ "$n" -lt "$full" ] || fail "SIG$sig: $n poses (full run: $full)"
  echo "SIG$sig: $n of $full poses, timing.json and map.pcd written"
done
echo "clic_offline end to end: outputs, APE, errors and signals as expected"
