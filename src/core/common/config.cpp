#include "clic/common/config.h"
#include "clic/common/options_loader.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>

namespace clic {
namespace {

/// A YAML document as a plain value tree. yaml-cpp nodes have reference semantics and their
/// non-const operator[] inserts keys, which makes bookkeeping fragile; yaml-cpp is used only to
/// parse and to emit. Maps keep their insertion (file) order.
struct Tree {
  enum class Kind { kNull, kScalar, kMap, kSeq };
  Kind kind = Kind::kNull;
  std::string scalar;
  bool quoted = false;  ///< written quoted in the source, or must be (a string default like "" or "true")
  std::string origin;   ///< "line 12" or "set by override 'a.b=3'" for messages; empty for defaults
  std::vector<std::pair<std::string, Tree>> map;
  std::vector<Tree> seq;

  bool IsScalarLike() const { return kind == Kind::kScalar || kind == Kind::kNull; }
  /// A leaf for UnusedKeys(): anything but a non-empty map or a sequence holding a map.
  bool IsLeaf() const {
    if (kind == Kind::kMap) return map.empty();
    if (kind == Kind::kSeq)
      return std::none_of(seq.begin(), seq.end(), [](const Tree& t) { return t.kind == Kind::kMap; });
    return true;
  }
};
using Kind = Tree::Kind;

Tree Scalar(std::string s, bool quoted = false) {
  Tree t;
  t.kind = Kind::kScalar;
  t.scalar = std::move(s);
  t.quoted = quoted;
  return t;
}

/// A decimal sequence index ("0", "12").
bool IsIndex(const std::string& s, size_t* index) {
  if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  *index = std::stoul(s);
  return true;
}

const Tree* Child(const Tree& t, const std::string& component) {
  if (t.kind == Kind::kMap) {
    for (const auto& [k, v] : t.map)
      if (k == component) return &v;
    return nullptr;
  }
  size_t i = 0;
  if (t.kind == Kind::kSeq && IsIndex(component, &i) && i < t.seq.size()) return &t.seq[i];
  return nullptr;
}

/// The entry `key` of a map, appended (null) if absent.
Tree& MapSlot(Tree& t, const std::string& key) {
  for (auto& [k, v] : t.map)
    if (k == key) return v;
  t.map.emplace_back(key, Tree{});
  return t.map.back().second;
}

std::vector<std::string> SplitKey(const std::string& key, const std::string& source) {
  std::vector<std::string> parts;
  size_t begin = 0;
  while (true) {
    const size_t dot = key.find('.', begin);
    parts.push_back(key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin));
    if (parts.back().empty())
      throw ConfigError("invalid config key '" + key + "' for " + source + " (empty path component)");
    if (dot == std::string::npos) return parts;
    begin = dot + 1;
  }
}

std::string JoinKey(const std::vector<std::string>& parts, size_t n) {
  std::string out;
  for (size_t i = 0; i < n; ++i) out += (i ? "." : "") + parts[i];
  return out;
}

std::string ChildPath(const std::string& path, const std::string& component) {
  return path.empty() ? component : path + "." + component;
}

bool StartsWith(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

std::string Describe(const Tree& t) {
  switch (t.kind) {
    case Kind::kNull: return "null (no value)";
    case Kind::kScalar: return "'" + (t.scalar.size() > 60 ? t.scalar.substr(0, 57) + "..." : t.scalar) + "'";
    case Kind::kMap: return "a map";
    case Kind::kSeq: return "a sequence of " + std::to_string(t.seq.size()) + " elements";
  }
  return "?";
}

std::string Origin(const YAML::Mark& mark, const std::string* fixed_origin) {
  if (fixed_origin) return *fixed_origin;
  return mark.line >= 0 ? "line " + std::to_string(mark.line + 1) : "";
}

/// Converts a parsed yaml-cpp node. `fixed_origin` (overrides) replaces the line numbers.
Tree FromYaml(const YAML::Node& node, const std::string& path, const std::string* fixed_origin,
              const std::string& source) {
  Tree t = node.IsScalar() ? Scalar(node.Scalar(), node.Tag() == "!") : Tree{};
  t.origin = Origin(node.Mark(), fixed_origin);
  if (node.IsSequence()) {
    t.kind = Kind::kSeq;
    for (size_t i = 0; i < node.size(); ++i)
      t.seq.push_back(FromYaml(node[i], ChildPath(path, std::to_string(i)), fixed_origin, source));
  } else if (node.IsMap()) {
    t.kind = Kind::kMap;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string origin = Origin(it->first.Mark(), fixed_origin);
      const std::string at = "config " + source + (origin.empty() ? "" : " (" + origin + ")");
      if (!it->first.IsScalar()) throw ConfigError(at + ": a map key under '" + path + "' is not a scalar");
      const std::string key = it->first.Scalar();
      const std::string full = ChildPath(path, key);
      if (key.empty() || key.find('.') != std::string::npos)
        throw ConfigError(at + ": key '" + full + "' is empty or contains '.', which dotted keys cannot address");
      if (Child(t, key)) throw ConfigError(at + ": duplicate key '" + full + "'");
      t.map.emplace_back(key, FromYaml(it->second, full, fixed_origin, source));
    }
  }
  return t;
}

// ---------------------------------------------------------------- scalars

bool ParseBool(const std::string& s, bool* v) {
  if (s == "true" || s == "True" || s == "TRUE") return *v = true, true;
  if (s == "false" || s == "False" || s == "FALSE") return *v = false, true;
  return false;
}

/// Strips one leading '+' (YAML allows it, from_chars does not).
std::pair<const char*, const char*> NumberRange(const std::string& s) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+' && b + 1 != e && b[1] != '-') ++b;
  return {b, e};
}

bool ParseInt64(const std::string& s, int64_t* v) {
  const auto [b, e] = NumberRange(s);
  const auto [p, ec] = std::from_chars(b, e, *v);
  return b != e && ec == std::errc() && p == e;
}

/// Decimal and exponent forms ("6", "-0.5", "1e-3") and YAML's .inf/-.inf/.nan; locale-independent.
bool ParseDouble(const std::string& s, double* v) {
  static const std::set<std::string> kInf = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const std::set<std::string> kNegInf = {"-.inf", "-.Inf", "-.INF"};
  static const std::set<std::string> kNan = {".nan", ".NaN", ".NAN"};
  if (kInf.count(s)) return *v = std::numeric_limits<double>::infinity(), true;
  if (kNegInf.count(s)) return *v = -std::numeric_limits<double>::infinity(), true;
  if (kNan.count(s)) return *v = std::numeric_limits<double>::quiet_NaN(), true;
  const auto [b, e] = NumberRange(s);
  const auto [p, ec] = std::from_chars(b, e, *v);
  return b != e && ec == std::errc() && p == e;
}

/// The shortest text that parses back to v exactly ("0.001", "0.3333333333333333"); `mark_integral`
/// writes integral values as "6.0" rather than "6" (for single options, not inside lists).
std::string FormatDouble(double v, bool mark_integral) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, res.ptr);
  if (mark_integral && s.find_first_not_of("-0123456789") == std::string::npos) s += ".0";
  return s;
}

/// Whether a string default must be quoted so that YAML readers keep it a string.
bool NeedsQuotes(const std::string& s) {
  static const std::set<std::string> kSpecial = {
      "~",   "null", "Null", "NULL", "true", "True", "TRUE", "false", "False", "FALSE", "yes", "Yes", "YES",
      "no",  "No",   "NO",   "on",   "On",   "ON",   "off",   "Off",   "OFF",  "y",   "Y",   "n",   "N"};
  double d = 0;
  return s.empty() || kSpecial.count(s) || ParseDouble(s, &d);
}

// ---------------------------------------------------------------- codecs: Decode, Encode, TypeName

bool DecodeScalar(const Tree& t, bool* v) { return t.kind == Kind::kScalar && ParseBool(t.scalar, v); }
bool DecodeScalar(const Tree& t, int64_t* v) { return t.kind == Kind::kScalar && ParseInt64(t.scalar, v); }
bool DecodeScalar(const Tree& t, double* v) { return t.kind == Kind::kScalar && ParseDouble(t.scalar, v); }
bool DecodeScalar(const Tree& t, int* v) {
  int64_t w = 0;
  if (!DecodeScalar(t, &w) || w < std::numeric_limits<int>::min() || w > std::numeric_limits<int>::max()) return false;
  *v = static_cast<int>(w);
  return true;
}
bool DecodeScalar(const Tree& t, std::string* v) {
  if (t.kind != Kind::kScalar) return false;
  *v = t.scalar;
  return true;
}

template <typename T>
bool Decode(const Tree& t, T* v, std::string* why) {
  if (DecodeScalar(t, v)) return true;
  *why = "got " + Describe(t);
  return false;
}

template <typename E>
bool Decode(const Tree& t, std::vector<E>* v, std::string* why) {
  if (t.kind != Kind::kSeq) {
    *why = "got " + Describe(t);
    return false;
  }
  v->assign(t.seq.size(), E{});
  for (size_t i = 0; i < t.seq.size(); ++i) {
    if (DecodeScalar(t.seq[i], &(*v)[i])) continue;
    *why = "element " + std::to_string(i) + " is " + Describe(t.seq[i]);
    return false;
  }
  return true;
}

bool Decode(const Tree& t, Eigen::Vector3d* v, std::string* why) {
  std::vector<double> d;
  if (!Decode(t, &d, why)) return false;
  if (d.size() != 3) {
    *why = "got " + Describe(t);
    return false;
  }
  *v = Eigen::Vector3d(d[0], d[1], d[2]);
  return true;
}

/// 16 numbers row-major, flat or as 4 rows of 4; the last row must be [0, 0, 0, 1].
bool Decode(const Tree& t, Eigen::Matrix4d* m, std::string* why) {
  Tree flat = t;
  const bool rows = t.kind == Kind::kSeq && t.seq.size() == 4 &&
                    std::all_of(t.seq.begin(), t.seq.end(), [](const Tree& r) { return r.kind == Kind::kSeq; });
  if (rows) {
    flat.seq.clear();
    for (size_t r = 0; r < 4; ++r) {
      if (t.seq[r].seq.size() != 4) {
        *why = "row " + std::to_string(r) + " has " + std::to_string(t.seq[r].seq.size()) + " elements";
        return false;
      }
      flat.seq.insert(flat.seq.end(), t.seq[r].seq.begin(), t.seq[r].seq.end());
    }
  }
  std::vector<double> d;
  if (!Decode(flat, &d, why)) return false;
  if (d.size() != 16) {
    *why = "got " + Describe(t);
    return false;
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) (*m)(r, c) = d[4 * r + c];
  const Eigen::RowVector4d last = m->row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6 || !last.allFinite()) {
    std::ostringstream os;
    os << "the last row is [" << last(0) << ", " << last(1) << ", " << last(2) << ", " << last(3)
       << "], not [0, 0, 0, 1]";
    *why = os.str();
    return false;
  }
  m->row(3) << 0, 0, 0, 1;
  return true;
}

Tree Encode(bool v) { return Scalar(v ? "true" : "false"); }
Tree Encode(int v) { return Scalar(std::to_string(v)); }
Tree Encode(int64_t v) { return Scalar(std::to_string(v)); }
Tree Encode(double v) { return Scalar(FormatDouble(v, true)); }
Tree Encode(const std::string& v) { return Scalar(v, NeedsQuotes(v)); }
template <typename E>
Tree Encode(const std::vector<E>& v) {
  Tree t;
  t.kind = Kind::kSeq;
  for (const E& e : v) {
    if constexpr (std::is_same_v<E, double>) t.seq.push_back(Scalar(FormatDouble(e, false)));
    else t.seq.push_back(Encode(e));
  }
  return t;
}
template <int R, int C>
Tree Encode(const Eigen::Matrix<double, R, C>& m) {  // row-major
  std::vector<double> v;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) v.push_back(m(r, c));
  return Encode(v);
}

const char* TypeName(const bool*) { return "bool (true/false)"; }
const char* TypeName(const int*) { return "int"; }
const char* TypeName(const int64_t*) { return "integer (int64)"; }
const char* TypeName(const double*) { return "double"; }
const char* TypeName(const std::string*) { return "string"; }
const char* TypeName(const std::vector<double>*) { return "list of doubles"; }
const char* TypeName(const std::vector<int>*) { return "list of ints"; }
const char* TypeName(const std::vector<std::string>*) { return "list of strings"; }
const char* TypeName(const Eigen::Vector3d*) { return "3-vector (sequence of 3 numbers)"; }
const char* TypeName(const Eigen::Matrix4d*) { return "4x4 transform (16 numbers, row-major, last row 0 0 0 1)"; }

// ---------------------------------------------------------------- helpers for messages and output

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

/// The candidate within two edits of key (closest first), or "".
template <typename Container>
std::string Nearest(const std::string& key, const Container& candidates) {
  std::string best;
  size_t best_distance = 3;
  for (const std::string& c : candidates) {
    const size_t d = EditDistance(key, c);
    if (d > 0 && d < best_distance) best = c, best_distance = d;
  }
  return best;
}

void CollectLeaves(const Tree& t, const std::string& path, std::vector<std::string>* out) {
  if (t.IsLeaf()) {
    if (!path.empty()) out->push_back(path);
  } else if (t.kind == Kind::kMap) {
    for (const auto& [k, v] : t.map) CollectLeaves(v, ChildPath(path, k), out);
  } else {
    for (size_t i = 0; i < t.seq.size(); ++i) CollectLeaves(t.seq[i], ChildPath(path, std::to_string(i)), out);
  }
}

/// Emits the effective tree in the file's key order (`src` is the matching file node, may be null),
/// keys absent from the file after those of the file.
void Emit(const Tree& eff, const Tree* src, YAML::Emitter& out) {
  switch (eff.kind) {
    case Kind::kNull: out << YAML::Null; return;
    case Kind::kScalar:
      if (eff.quoted) out << YAML::DoubleQuoted;
      out << eff.scalar;
      return;
    case Kind::kSeq: {
      const bool flat = std::all_of(eff.seq.begin(), eff.seq.end(), [](const Tree& t) { return t.IsScalarLike(); });
      out << (flat ? YAML::Flow : YAML::Block) << YAML::BeginSeq;
      for (size_t i = 0; i < eff.seq.size(); ++i)
        Emit(eff.seq[i], src && src->kind == Kind::kSeq && i < src->seq.size() ? &src->seq[i] : nullptr, out);
      out << YAML::EndSeq;
      return;
    }
    case Kind::kMap: {
      std::vector<std::string> order;
      if (src && src->kind == Kind::kMap)
        for (const auto& [k, v] : src->map)
          if (Child(eff, k)) order.push_back(k);
      for (const auto& [k, v] : eff.map)
        if (std::find(order.begin(), order.end(), k) == order.end()) order.push_back(k);
      out << YAML::BeginMap;
      for (const std::string& k : order) {
        out << YAML::Key << k << YAML::Value;
        Emit(*Child(eff, k), src ? Child(*src, k) : nullptr, out);
      }
      out << YAML::EndMap;
      return;
    }
  }
}

}  // namespace

// ---------------------------------------------------------------- shared state

struct Config::State {
  std::string source;
  Tree doc;                         ///< the file with the overrides applied
  Tree effective;                   ///< what was used: values read (as written) and defaults
  std::set<std::string> touched;    ///< every key given to Get/Require/Has/Size
  std::set<std::string> read;       ///< keys given to Get/Require (their subtree counts as used)
  std::set<std::string> defaulted;  ///< keys read but absent (candidates for "did you mean")

  const Tree* Find(const std::vector<std::string>& parts) const {
    const Tree* t = &doc;
    for (const auto& p : parts)
      if (!(t = Child(*t, p))) return nullptr;
    return t;
  }

  std::string Where(const Tree& node) const {
    return "in " + source + (node.origin.empty() ? "" : " (" + node.origin + ")");
  }

  bool IsUsed(const std::string& leaf) const {
    for (const auto& k : touched)
      if (k == leaf || StartsWith(k, leaf + ".")) return true;
    for (const auto& k : read)
      if (StartsWith(leaf, k + ".")) return true;
    return false;
  }

  std::vector<std::string> Unused() const {
    std::vector<std::string> leaves, unused;
    CollectLeaves(doc, "", &leaves);
    for (const auto& l : leaves)
      if (!IsUsed(l)) unused.push_back(l);
    std::sort(unused.begin(), unused.end());
    return unused;
  }

  /// The effective-tree node at parts, created as needed and shaped like the file (a number is a
  /// sequence index unless the file has a map there).
  Tree& EffectiveAt(const std::vector<std::string>& parts) {
    Tree* cur = &effective;
    const Tree* src = &doc;
    for (const auto& p : parts) {
      size_t index = 0;
      const bool is_index = IsIndex(p, &index);
      const bool as_seq = is_index && !(src && src->kind == Kind::kMap);
      if (cur->kind != (as_seq ? Kind::kSeq : Kind::kMap)) {
        *cur = Tree{};
        cur->kind = as_seq ? Kind::kSeq : Kind::kMap;
      }
      const Tree* src_child = src ? Child(*src, p) : nullptr;
      if (as_seq) {
        while (cur->seq.size() <= index) cur->seq.push_back(Placeholder(src, cur->seq.size()));
        cur = &cur->seq[index];
      } else {
        cur = &MapSlot(*cur, p);
      }
      src = src_child;
    }
    return *cur;
  }

  static Tree Placeholder(const Tree* src_seq, size_t i) {
    Tree t;
    if (src_seq && src_seq->kind == Kind::kSeq && i < src_seq->seq.size() && src_seq->seq[i].kind == Kind::kMap)
      t.kind = Kind::kMap;
    return t;
  }

  /// Has/Size on a present node: a leaf is copied; a map or a sequence of maps gets its shape.
  void Mirror(const std::vector<std::string>& parts, const Tree& node) {
    Tree& e = EffectiveAt(parts);
    if (node.IsLeaf()) {
      e = node;
    } else if (e.kind != node.kind) {
      e = Tree{};
      e.kind = node.kind;
    }
    if (node.kind == Kind::kSeq && !node.IsLeaf())
      while (e.seq.size() < node.seq.size()) e.seq.push_back(Placeholder(&node, e.seq.size()));
  }

  void SetOverride(const std::vector<std::string>& parts, const std::string& text, Tree value);
};

void Config::State::SetOverride(const std::vector<std::string>& parts, const std::string& text, Tree value) {
  const std::string what = "override '" + text + "' for " + source + ": ";
  Tree* cur = &doc;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    size_t index = 0;
    const bool is_index = IsIndex(p, &index);
    if (cur->kind == Kind::kNull) cur->kind = is_index ? Kind::kSeq : Kind::kMap;
    if (cur->kind == Kind::kScalar)
      throw ConfigError(what + "'" + JoinKey(parts, i) + "' is a value, not a map or a sequence");
    if (cur->kind == Kind::kMap) {
      cur = &MapSlot(*cur, p);
      continue;
    }
    if (!is_index)
      throw ConfigError(what + "'" + JoinKey(parts, i) + "' is a sequence; '" + p + "' is not an index");
    if (index > cur->seq.size())
      throw ConfigError(what + "index " + p + " is past the end of '" + JoinKey(parts, i) + "' (" +
                        std::to_string(cur->seq.size()) + " elements; index " + std::to_string(cur->seq.size()) +
                        " appends)");
    if (index == cur->seq.size()) cur->seq.emplace_back();
    cur = &cur->seq[index];
  }
  *cur = std::move(value);
}

// ---------------------------------------------------------------- Config

Config::Config(std::shared_ptr<State> state) : state_(std::move(state)) {}

namespace {

std::string ReadFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError("cannot open config file '" + path + "': no such file");
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError("cannot open config file '" + path + "': it is a directory");
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.is_open() || in.bad()) throw ConfigError("cannot read config file '" + path + "'");
  return text;
}

/// Overlays `top` on `base`: maps key by key (recursively), anything else replaced.
void Overlay(const Tree& top, Tree* base) {
  if (top.kind != Kind::kMap || base->kind != Kind::kMap) {
    *base = top;
    return;
  }
  for (const auto& [k, v] : top.map) {
    auto it = std::find_if(base->map.begin(), base->map.end(), [&](const auto& e) { return e.first == k; });
    if (it == base->map.end()) base->map.emplace_back(k, v);
    else Overlay(v, &it->second);
  }
}

void PrefixOrigins(const std::string& file, Tree* t) {
  if (!t->origin.empty()) t->origin = file + " " + t->origin;
  for (auto& [k, v] : t->map) PrefixOrigins(file, &v);
  for (Tree& v : t->seq) PrefixOrigins(file, &v);
}

}  // namespace

Config Config::FromFile(const std::string& path) {
  Config c = FromString(ReadFile(path), path);
  // base: FILE (relative to this one): the base's keys first, this file's over them.
  std::vector<std::string> chain = {path};
  while (const Tree* b = Child(c.state_->doc, "base")) {
    if (b->kind != Kind::kScalar || b->scalar.empty()) throw ConfigError("config " + path + ": base must name a file");
    const std::string base_path = (std::filesystem::path(chain.back()).parent_path() / b->scalar).lexically_normal().string();
    if (chain.size() > 8 || std::find(chain.begin(), chain.end(), base_path) != chain.end()) {
      throw ConfigError("config " + path + ": the chain of base files loops or is too long (" + base_path + ")");
    }
    Config base = FromString(ReadFile(base_path), base_path);
    PrefixOrigins(std::filesystem::path(base_path).filename().string(), &base.state_->doc);
    Tree top = c.state_->doc;
    top.map.erase(std::remove_if(top.map.begin(), top.map.end(), [](const auto& e) { return e.first == "base"; }),
                  top.map.end());
    Overlay(top, &base.state_->doc);
    c.state_->doc = base.state_->doc;
    chain.push_back(base_path);
  }
  return c;
}

Config Config::FromString(const std::string& yaml, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    const std::string at = e.mark.is_null() ? "" : " at line " + std::to_string(e.mark.line + 1) + ", column " +
                                                       std::to_string(e.mark.column + 1);
    throw ConfigError("cannot parse config " + name + ": YAML error" + at + ": " + e.msg);
  }
  auto state = std::make_shared<State>();
  state->source = name;
  if (root.IsMap()) {
    state->doc = FromYaml(root, "", nullptr, name);
  } else if (root.IsDefined() && !root.IsNull()) {
    throw ConfigError("config " + name + ": the top level must be a map of keys, got " +
                      (root.IsSequence() ? "a sequence" : "a scalar"));
  }
  state->doc.kind = Kind::kMap;
  state->effective.kind = Kind::kMap;
  return Config(state);
}

void Config::ApplyOverrides(const std::vector<std::string>& overrides) {
  for (const std::string& text : overrides) {
    const size_t eq = text.find('=');
    if (eq == std::string::npos)
      throw ConfigError("malformed override '" + text + "' for " + state_->source +
                        " (expected dotted.key=value, e.g. estimator.eta=6)");
    std::string key = text.substr(0, eq);
    const std::string value = text.substr(eq + 1);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    if (key.empty()) throw ConfigError("malformed override '" + text + "' for " + state_->source + " (empty key)");
    const auto parts = SplitKey(key, state_->source);
    const std::string origin = "set by override '" + text + "'";
    Tree tree = Scalar("", true);
    if (value.find_first_not_of(" \t") != std::string::npos) {
      try {
        tree = FromYaml(YAML::Load(value), key, &origin, state_->source);
      } catch (const YAML::Exception& e) {
        throw ConfigError("cannot parse the value of override '" + text + "' for " + state_->source + ": " + e.msg +
                          " (quote it: " + key + "='\"...\"')");
      }
    }
    tree.origin = origin;
    state_->SetOverride(parts, text, std::move(tree));
  }
}

template <typename T>
T Config::Read(const std::string& key, const T* default_value) const {
  State& s = *state_;
  const auto parts = SplitKey(key, s.source);
  s.touched.insert(key);
  s.read.insert(key);
  const Tree* node = s.Find(parts);
  if (!node) {
    if (!default_value) {
      std::vector<std::string> unused = s.Unused();
      const std::string near = Nearest(key, unused);
      throw ConfigError("missing required key '" + key + "' in " + s.source +
                        (near.empty() ? "" : " (found '" + near + "' -- a typo?)"));
    }
    s.defaulted.insert(key);
    s.EffectiveAt(parts) = Encode(*default_value);
    return *default_value;
  }
  T value{};
  std::string why;
  if (!Decode(*node, &value, &why))
    throw ConfigError("key '" + key + "' " + s.Where(*node) + ": expected " + TypeName(&value) + ", " + why);
  s.EffectiveAt(parts) = *node;
  return value;
}

template bool Config::Read<bool>(const std::string&, const bool*) const;
template int Config::Read<int>(const std::string&, const int*) const;
template int64_t Config::Read<int64_t>(const std::string&, const int64_t*) const;
template double Config::Read<double>(const std::string&, const double*) const;
template std::string Config::Read<std::string>(const std::string&, const std::string*) const;
template std::vector<double> Config::Read<std::vector<double>>(const std::string&, const std::vector<double>*) const;
template std::vector<int> Config::Read<std::vector<int>>(const std::string&, const std::vector<int>*) const;
template std::vector<std::string> Config::Read<std::vector<std::string>>(const std::string&,
                                                                         const std::vector<std::string>*) const;
template Eigen::Vector3d Config::Read<Eigen::Vector3d>(const std::string&, const Eigen::Vector3d*) const;
template Eigen::Matrix4d Config::Read<Eigen::Matrix4d>(const std::string&, const Eigen::Matrix4d*) const;

bool Config::Has(const std::string& key) const {
  const auto parts = SplitKey(key, state_->source);
  state_->touched.insert(key);
  const Tree* node = state_->Find(parts);
  if (node) state_->Mirror(parts, *node);
  return node != nullptr;
}

size_t Config::Size(const std::string& key) const {
  const auto parts = SplitKey(key, state_->source);
  state_->touched.insert(key);
  const Tree* node = state_->Find(parts);
  if (!node) return 0;
  if (node->kind != Kind::kSeq)
    throw ConfigError("key '" + key + "' " + state_->Where(*node) + ": expected a sequence, got " + Describe(*node));
  state_->Mirror(parts, *node);
  return node->seq.size();
}

std::vector<std::string> Config::UnusedKeys() const { return state_->Unused(); }

void Config::WarnUnused(const Logger& log) const {
  for (const std::string& key : state_->Unused()) {
    const std::string near = Nearest(key, state_->defaulted);
    log.LogOnce(LogLevel::kWarn, "config-unused-key:" + state_->source + ":" + key,
                "config " + state_->source + ": unknown key '" + key + "' (ignored) -- a typo?" +
                    (near.empty() ? "" : " Did you mean '" + near + "'?"));
  }
}

std::string Config::EffectiveYaml() const {
  YAML::Emitter out;
  out.SetIndent(2);
  Emit(state_->effective, &state_->doc, out);
  std::string text = "# Effective configuration: " + state_->source + " with overrides and the defaults used.\n";
  text += out.c_str();
  text += "\n";
  for (const std::string& key : state_->Unused()) text += "# unused key (ignored): " + key + "\n";
  return text;
}

void Config::SaveEffective(const std::string& path) const {
  std::ofstream out(path);
  out << EffectiveYaml();
  out.close();
  if (!out) throw ConfigError("cannot write the effective config of " + state_->source + " to '" + path + "'");
}

const std::string& Config::Source() const { return state_->source; }

}  // namespace clic

namespace clic::options_detail {

std::string Readable(const std::string& check) {
  std::string s = check;
  while (s.size() >= 2 && s.front() == '(' && s.back() == ')') s = s.substr(1, s.size() - 2);
  if (s.rfind("OneOf(x, ", 0) == 0 && s.back() == ')') {
    std::string list = s.substr(9, s.size() - 10), out;
    for (char ch : list) {
      if (ch != '"') out += ch;
    }
    for (size_t i = 0; (i = out.find(", , ", i)) != std::string::npos;) out.replace(i, 4, ", \"\", ");
    if (out.rfind(", ", 0) == 0) out = "\"\"" + out;
    return "one of: " + out;
  }
  if (s == "!x.empty()") return "not empty";
  for (size_t i = 0; (i = s.find(" && ", i)) != std::string::npos;) s.replace(i, 4, " and ");
  for (size_t i = 0; (i = s.find("x ", i)) != std::string::npos;) {
    if (i == 0 || s[i - 1] == ' ') s.erase(i, 2);
    else ++i;
  }
  return s;
}

Eigen::Isometry3d ToIsometry(const Eigen::Matrix4d& m, const std::string& key, const std::string& source) {
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3) || !(R.determinant() > 0.0)) {
    throw ConfigError("config " + source + ": " + key + ": the rotation part is not a rotation matrix");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

}  // namespace clic::options_detail
