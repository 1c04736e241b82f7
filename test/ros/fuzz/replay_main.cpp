// Runs a fuzz target (LLVMFuzzerTestOneInput) without libFuzzer, for gcc builds and CTest: on every
// file of the corpus directories (or files) given, then on --mutations pseudo-random mutations of them
// (fixed --seed: bit flips, interesting values, truncations, insertions, erasures, copies, splices).
// A violated invariant or a crash ends the process (abort, signal); exit 0 means every input passed.
//   fuzz_NAME_replay [--mutations N] [--seed S] CORPUS...
//   fuzz_NAME_replay --write-seeds DIR     writes the target's seed inputs (FuzzSeeds()) into DIR
// The seed corpus in test/ros/fuzz/corpus/NAME is made with --write-seeds. An input that crashes is saved to
// replay-crash.bin in the working directory, to rerun here or with the libFuzzer build (scripts/fuzz).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "fuzz_input.h"  // Seed, FuzzSeeds (defined by each fuzz target next to its input decoder)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace clic::fuzz {
namespace {

/// Default mutation count: in a Release build the PointCloud2 replay takes 1-3 s, the Imu one 0.2 s.
constexpr int kDefaultMutations = 100000;
/// Mutated inputs grow no larger than this.
constexpr size_t kMaxInputBytes = 1 << 16;
constexpr const char* kCrashFile = "replay-crash.bin";

/// The input being run, for the crash handler: a signal handler reaches nothing but statics.
struct CurrentInput {
  const std::vector<uint8_t>* bytes = nullptr;
  char name[512] = "";
};
CurrentInput current;

/// write(2) with its result dropped: a crash handler has no way left to report a failed write.
void WriteOrIgnore(int fd, const void* data, size_t size) {
  if (write(fd, data, size) < 0) return;
}

/// Saves the current input and its name (async-signal-safe calls only), then dies of the same signal.
void SaveInputAndDie(int sig) {
  const int fd = open(kCrashFile, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0 && current.bytes != nullptr) WriteOrIgnore(fd, current.bytes->data(), current.bytes->size());
  if (fd >= 0) close(fd);
  const char head[] = "\nfuzz replay: crashed on ";
  const char tail[] = "; the input is saved in replay-crash.bin\n";
  WriteOrIgnore(STDERR_FILENO, head, sizeof(head) - 1);
  WriteOrIgnore(STDERR_FILENO, current.name, strlen(current.name));
  WriteOrIgnore(STDERR_FILENO, tail, sizeof(tail) - 1);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void Run(const std::vector<uint8_t>& input, const std::string& name) {
  current.bytes = &input;
  std::snprintf(current.name, sizeof(current.name), "%s", name.c_str());
  // An empty vector's data() may be null; libFuzzer passes a valid pointer with size 0.
  const uint8_t empty = 0;
  LLVMFuzzerTestOneInput(input.empty() ? &empty : input.data(), input.size());
}

std::vector<uint8_t> ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// One to four random edits of b (a corpus input).
std::vector<uint8_t> Mutate(std::vector<uint8_t> b, const std::vector<std::vector<uint8_t>>& corpus,
                            std::mt19937_64* rng) {
  const auto below = [rng](size_t n) { return n == 0 ? size_t{0} : static_cast<size_t>((*rng)() % n); };
  constexpr uint8_t kBytes[] = {0x00, 0x01, 0x7F, 0x80, 0xDF, 0xE0, 0xFE, 0xFF};
  constexpr uint64_t kWords[] = {0x00000000u, 0xFFFFFFFFu, 0x7FFFFFFFu, 0x80000000u,
                                 0x7FC00000u /* NaN */, 0x7F800000u /* inf */, 0xFF800000u /* -inf */};
  const int edits = 1 + static_cast<int>(below(4));
  for (int k = 0; k < edits; ++k) {
    switch (below(9)) {
      case 0: if (!b.empty()) b[below(b.size())] ^= static_cast<uint8_t>(1u << below(8)); break;
      case 1: if (!b.empty()) b[below(b.size())] = static_cast<uint8_t>((*rng)()); break;
      case 2: if (!b.empty()) b[below(b.size())] = kBytes[below(std::size(kBytes))]; break;
      case 3:
        if (b.size() >= 4) {
          const uint32_t w = static_cast<uint32_t>(kWords[below(std::size(kWords))]);
          std::memcpy(b.data() + below(b.size() - 3), &w, 4);
        }
        break;
      case 4: b.resize(below(b.size() + 1)); break;
      case 5: {
        std::vector<uint8_t> ins(1 + below(16));
        for (uint8_t& x : ins) x = static_cast<uint8_t>((*rng)());
        b.insert(b.begin() + below(b.size() + 1), ins.begin(), ins.end());
        break;
      }
      case 6: {
        const size_t at = below(b.size() + 1), n = std::min(b.size() - at, 1 + below(16));
        b.erase(b.begin() + at, b.begin() + at + n);
        break;
      }
      case 7:
        if (!b.empty()) {
          const size_t from = below(b.size()), n = std::min(b.size() - from, 1 + below(32));
          const std::vector<uint8_t> chunk(b.begin() + from, b.begin() + from + n);
          b.insert(b.begin() + below(b.size() + 1), chunk.begin(), chunk.end());
        }
        break;
      case 8: {  // splice: this input's head, another's tail
        const std::vector<uint8_t>& other = corpus[below(corpus.size())];
        b.resize(below(b.size() + 1));
        b.insert(b.end(), other.begin() + below(other.size() + 1), other.end());
        break;
      }
    }
  }
  if (b.size() > kMaxInputBytes) b.resize(kMaxInputBytes);
  return b;
}

int WriteSeeds(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  size_t bytes = 0;
  const std::vector<Seed> seeds = FuzzSeeds();
  for (const Seed& s : seeds) {
    std::ofstream out(dir / s.first, std::ios::binary);
    out.write(reinterpret_cast<const char*>(s.second.data()), static_cast<std::streamsize>(s.second.size()));
    if (!out) {
      std::fprintf(stderr, "fuzz replay: cannot write %s\n", (dir / s.first).c_str());
      return 1;
    }
    bytes += s.second.size();
  }
  std::printf("fuzz replay: wrote %zu seeds (%zu bytes) to %s\n", seeds.size(), bytes, dir.c_str());
  return 0;
}

int Usage(const char* argv0, int code) {
  std::fprintf(code == 0 ? stdout : stderr,
               "usage: %s [--mutations N] [--seed S] CORPUS_DIR_OR_FILE...\n"
               "       %s --write-seeds DIR\n"
               "Runs the fuzz target on every corpus file, then on N mutations of them (default %d, seed 1).\n",
               argv0, argv0, kDefaultMutations);
  return code;
}

/// The files of the given directories and files, sorted (a fixed order); false if a path is missing.
bool ListFiles(const std::vector<std::filesystem::path>& paths, std::vector<std::filesystem::path>* files) {
  for (const auto& p : paths) {
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p)) {
        if (e.is_regular_file()) files->push_back(e.path());
      }
    } else if (std::filesystem::is_regular_file(p)) {
      files->push_back(p);
    } else {
      std::fprintf(stderr, "fuzz replay: no such corpus file or directory: %s\n", p.c_str());
      return false;
    }
  }
  std::sort(files->begin(), files->end());
  return true;
}

/// Every corpus file, then `mutations` mutations of randomly picked ones.
void Replay(const std::vector<std::filesystem::path>& files, long mutations, uint64_t seed) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::vector<uint8_t>> corpus;
  size_t corpus_bytes = 0;
  for (const auto& f : files) {
    corpus.push_back(ReadFile(f));
    corpus_bytes += corpus.back().size();
    Run(corpus.back(), f.string());
  }
  if (corpus.empty()) corpus.emplace_back();  // mutations of the empty input
  std::mt19937_64 rng(seed);
  for (long k = 0; k < mutations; ++k) {
    const size_t from = static_cast<size_t>(rng() % corpus.size());
    const std::vector<uint8_t> input = Mutate(corpus[from], corpus, &rng);
    Run(input, "mutation " + std::to_string(k) + " (seed " + std::to_string(seed) + ") of " +
                   (files.empty() ? std::string("the empty input") : files[from].string()));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("fuzz replay: %zu corpus inputs (%zu bytes) and %ld mutations (seed %llu) passed in %.2f s\n",
              files.size(), corpus_bytes, mutations, static_cast<unsigned long long>(seed), seconds);
}

}  // namespace
}  // namespace clic::fuzz

int main(int argc, char** argv) {
  using namespace clic::fuzz;
  long mutations = kDefaultMutations;
  uint64_t seed = 1;
  std::vector<std::filesystem::path> paths;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--help" || arg == "-h") return Usage(argv[0], 0);
    if (arg == "--write-seeds" && has_value) return WriteSeeds(argv[++i]);
    if (arg == "--mutations" && has_value) {
      mutations = std::strtol(argv[++i], nullptr, 10);
    } else if (arg == "--seed" && has_value) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (arg.rfind("-", 0) == 0) {
      std::fprintf(stderr, "fuzz replay: unknown or incomplete option '%s'\n", arg.c_str());
      return Usage(argv[0], 2);
    } else {
      paths.emplace_back(arg);
    }
  }
  std::vector<std::filesystem::path> files;
  if (!ListFiles(paths, &files)) return 2;
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SaveInputAndDie);
  Replay(files, mutations, seed);
  return 0;
}
