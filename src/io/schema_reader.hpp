#pragma once
// The scenario schema's machinery, internal to src/io: the TOML table reader with
// its messages, the TOML writer of the resolved echo, and Field<T>, one key declared once
// (its reader, its echo and its documentation), with the builders the schema tables use
// (scenario/schema_*.cpp, laws.cpp). Option<V> is one registered choice of a law or an option
// (a name, its constructor, its keys); choice() reads one by name.
#include "electrodem/core/error.hpp"
#include "electrodem/core/vec3.hpp"
#include "electrodem/io/input_file.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/io/schema.hpp"
#include "electrodem/io/suggest.hpp"
#include "electrodem/io/units.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace electrodem::io::schema {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ------------------------------------------------------------------ enum names

/// The registered names of an enum's values (name -> value; never a position).
template <class E>
using Names = std::vector<std::pair<std::string_view, E>>;

/// The registered name of v; a value with no name is a bug of the table, not of the input.
template <class E>
std::string nameOf(const Names<E>& names, E v) {
  for (const auto& [n, e] : names)
    if (e == v) return std::string(n);
  throw std::logic_error("io::schema: a value with no registered name");
}

template <class E>
std::string listOf(const Names<E>& names) {
  std::string s = "one of";
  for (std::size_t k = 0; k < names.size(); ++k)
    s += (k == 0 ? " \"" : ", \"") + std::string(names[k].first) + "\"";
  return s;
}

// ------------------------------------------------------------------ errors

/// Tables and arrays nested deeper than this are shown as "{ ... }" and "[ ... ]" in
/// messages: a table header of 15000 dotted parts made the renderer recurse 15000 deep
/// (a stack overflow, exit 139).
constexpr int kMaxRenderDepth = 8;

inline void renderTo(const toml::node& n, std::string& out, int depth) {
  // Arrays and tables element by element, in toml++'s inline layout ("[ 1, 2 ]",
  // "{ a = 1 }"): toml++ 3.3's formatter sizes them up by casting log10(|v|) of each float
  // to size_t unchecked, undefined for |v| < 0.1, inf and nan (found by fuzz/fuzz_scenario:
  // `[1e-5]` under an unknown key). Scalars are still printed by toml++.
  if (const toml::array* a = n.as_array()) {
    if (a->empty()) {
      out += "[]";
    } else if (depth >= kMaxRenderDepth) {
      out += "[ ... ]";
    } else {
      out += "[ ";
      for (std::size_t i = 0; i < a->size(); ++i) {
        if (i) out += ", ";
        renderTo(*a->get(i), out, depth + 1);
      }
      out += " ]";
    }
    return;
  }
  if (const toml::table* t = n.as_table()) {
    if (t->empty()) {
      out += "{}";
    } else if (depth >= kMaxRenderDepth) {
      out += "{ ... }";
    } else {
      out += "{ ";
      bool first = true;
      for (const auto& [k, v] : *t) {
        std::ostringstream key;
        key << k;
        out += (first ? "" : ", ") + key.str() + " = ";
        renderTo(v, out, depth + 1);
        first = false;
      }
      out += " }";
    }
    return;
  }
  // Floats in the shortest form that reads back (-0.1, not toml++'s -0.10000000000000001;
  // the rule of core/error.hpp), with ".0" kept on whole numbers so "expected an integer;
  // got 3.0" still shows why.
  if (const auto* f = n.as_floating_point()) {
    const double v = f->get();
    if (std::isinf(v)) {
      out += v > 0 ? "inf" : "-inf";
      return;
    }
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    const std::string_view text(buf, static_cast<std::size_t>(res.ptr - buf));
    out += text;
    if (text.find_first_of(".eEn") == std::string_view::npos) out += ".0";
    return;
  }
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });
  out += os.str();
}

/// A value as a message shows it: nesting cut at kMaxRenderDepth, the text at kMaxEchoChars
/// (a 1e6-element array or a 10 MB string was printed whole).
inline std::string render(const toml::node& n) {
  std::string out;
  renderTo(n, out, 0);
  return cutForMessage(std::move(out));
}

/// The source path of what an override (--set) brings: messages name the override.
inline std::string overrideSource(const std::string& text) {
  return "--set " + echoed(text);
}
inline bool isOverrideSource(const std::string& path) {
  return path.rfind("--set ", 0) == 0;
}

[[noreturn]] inline void fail(const std::string& file, const toml::source_region& src,
                              const std::string& key, const std::string& problem,
                              const std::string& got = {}, const std::string& accepted = {},
                              const std::string& nearest = {}) {
  // A node made by --set carries the path "--set <override>": report that instead of the
  // file (without a line: an override has one).
  const std::string where = src.path && !src.path->empty() ? *src.path : file;
  std::string msg = where;
  if (src.begin.line > 0 && !isOverrideSource(where)) msg += ":" + std::to_string(src.begin.line);
  msg += ": " + key + ": " + problem;
  if (!got.empty()) msg += "; got " + got;
  // An unknown name close to a known one (io/suggest.hpp): the likely slip first.
  if (!nearest.empty()) msg += "; did you mean " + nearest + "?";
  if (!accepted.empty()) msg += (nearest.empty() ? "; accepted: " : " accepted: ") + accepted;
  throw ScenarioError(msg);
}

// ------------------------------------------------------------------ reader

/// "\"name\"", or empty for none (a "did you mean" of enum values).
inline std::string quoted(const std::optional<std::string>& name) {
  return name ? "\"" + *name + "\"" : std::string();
}

/// Reads one table: every key read is marked, finish() rejects the keys nobody read.
class Reader {
public:
  /// warnings (may be null) collects what the reader drops with a warning (a --set that
  /// switched an option: the former option's keys).
  Reader(const toml::table& t, std::string path, const std::string& file,
         std::vector<std::string>* warnings = nullptr)
      : t_(t), path_(std::move(path)), file_(file), warnings_(warnings) {}
  /// A sub-table's reader: the parent's file and warnings.
  Reader(const toml::table& t, std::string path, const Reader& parent)
      : Reader(t, std::move(path), parent.file_, parent.warnings_) {}

  bool seen(std::string_view k) const { return seen_.count(std::string(k)) > 0; }
  void warn(std::string w) const {
    if (warnings_) warnings_->push_back(std::move(w));
  }

  std::string key(std::string_view k) const {
    return path_.empty() ? std::string(k) : path_ + "." + std::string(k);
  }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  const toml::source_region& source() const { return t_.source(); }
  int line() const { return static_cast<int>(t_.source().begin.line); }
  /// The table's line in the file; 0 when the file has no such table (absent, or made by
  /// --set), so that a build-time message names no line of the file that is not there.
  int fileLine() const {
    const auto& p = t_.source().path;
    return p && !p->empty() && !isOverrideSource(*p) ? line() : 0;
  }

  const toml::node* get(std::string_view k) {
    if (seen_.insert(std::string(k)).second) asked_.emplace_back(k);
    return t_.get(k);
  }
  bool has(std::string_view k) const { return t_.contains(k); }

  [[noreturn]] void missing(std::string_view k, const std::string& accepted) const {
    fail(file_, t_.source(), key(k), "missing required key", {}, accepted);
  }
  [[noreturn]] void bad(const toml::node& n, std::string_view k, const std::string& problem,
                        const std::string& accepted, const std::string& nearest = {}) const {
    fail(file_, n.source(), key(k), problem, render(n), accepted, nearest);
  }

  using Check = std::function<bool(double)>;

  /// unit: the key's unit in the schema ("s", "N/C"): a string "100 ms" is then read in it
  /// (io/units.hpp); "-" or empty takes numbers only.
  double number(std::string_view k, std::optional<double> def, const Check& ok,
                const std::string& accepted, std::string_view unit = {}) {
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, "a number, " + accepted);
      return *def;
    }
    return numberOf(*n, key(k), ok, accepted, unit);
  }
  double numberOf(const toml::node& n, const std::string& fullKey, const Check& ok,
                  const std::string& accepted, std::string_view unit = {}) const {
    double v = 0.0;
    if (auto i = n.as_integer())
      v = static_cast<double>(i->get());
    else if (auto f = n.as_floating_point())
      v = f->get();
    else if (auto text = n.as_string(); text && !unit.empty()) {
      const UnitValue u = valueInUnit(text->get(), unit);
      if (!u.value) fail(file_, n.source(), fullKey, u.problem, render(n), accepted);
      v = *u.value;
    } else
      fail(file_, n.source(), fullKey, "wrong type (expected a number)", render(n), accepted);
    if (std::isnan(v) || !ok(v))
      fail(file_, n.source(), fullKey, "value out of range", render(n), accepted);
    return v;
  }

  std::int64_t integer(std::string_view k, std::optional<std::int64_t> def, std::int64_t lo,
                       std::int64_t hi) {
    const std::string accepted =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, accepted);
      return *def;
    }
    auto i = n->as_integer();
    if (!i) bad(*n, k, "wrong type (expected an integer)", accepted);
    if (i->get() < lo || i->get() > hi) bad(*n, k, "value out of range", accepted);
    return i->get();
  }

  bool boolean(std::string_view k, bool def) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto b = n->as_boolean();
    if (!b) bad(*n, k, "wrong type (expected a boolean)", "true or false");
    return b->get();
  }

  std::string string(std::string_view k, std::optional<std::string> def,
                     const std::string& accepted = "a non-empty string") {
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, accepted);
      return *def;
    }
    auto s = n->as_string();
    if (!s) bad(*n, k, "wrong type (expected a string)", accepted);
    if (s->get().empty()) bad(*n, k, "value out of range", accepted);
    return s->get();
  }

  template <class E>
  E choice(std::string_view k, E def, const Names<E>& names) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto s = n->as_string();
    if (!s) bad(*n, k, "wrong type (expected a string)", listOf(names));
    std::vector<std::string> known;
    for (const auto& [name, e] : names) {
      if (name == s->get()) return e;
      known.emplace_back(name);
    }
    bad(*n, k, "unknown value", listOf(names), quoted(nearestName(s->get(), known)));
  }

  Vec3 vec(std::string_view k, std::optional<Vec3> def, const std::string& accepted = "finite") {
    const toml::node* n = get(k);
    if (!n) {
      if (!def) missing(k, "an array of 3 numbers, " + accepted);
      return *def;
    }
    auto a = n->as_array();
    const std::string acc = "an array of 3 numbers, " + accepted;
    if (!a) bad(*n, k, "wrong type (expected an array of 3 numbers)", acc);
    if (a->size() != 3) bad(*n, k, "wrong length (expected 3 numbers)", acc);
    double c[3];
    for (std::size_t d = 0; d < 3; ++d)
      c[d] = numberOf(
          *a->get(d), key(k) + "[" + std::to_string(d) + "]",
          [](double v) { return std::isfinite(v); }, "a finite number");
    return {c[0], c[1], c[2]};
  }

  /// A sub-table (absent: an empty one, so defaults apply).
  const toml::table& table(std::string_view k) {
    static const toml::table kEmpty;
    const toml::node* n = get(k);
    if (!n) return kEmpty;
    auto t = n->as_table();
    if (!t) bad(*n, k, "wrong type (expected a table)", "a table [" + key(k) + "]");
    return *t;
  }
  /// An array of tables (absent: empty).
  std::vector<const toml::table*> tables(std::string_view k) {
    std::vector<const toml::table*> out;
    const toml::node* n = get(k);
    if (!n) return out;
    auto a = n->as_array();
    const std::string acc = "an array of tables [[" + key(k) + "]]";
    if (!a) bad(*n, k, "wrong type (expected an array of tables)", acc);
    for (std::size_t i = 0; i < a->size(); ++i) {
      auto t = a->get(i)->as_table();
      if (!t) bad(*a->get(i), k, "wrong type (expected an array of tables)", acc);
      out.push_back(t);
    }
    return out;
  }

  /// Rejects keys nobody read, with the nearest known key and the table's keys (the keys
  /// this reader asked for, in the schema's order).
  void finish() const {
    for (const auto& [k, n] : t_) {
      if (seen_.count(std::string(k.str()))) continue;
      const auto nearest = nearestName(k.str(), asked_);
      std::string list;
      for (const std::string& a : asked_) list += (list.empty() ? "" : ", ") + a;
      const std::string where =
          path_.empty() ? "the sections and keys of the top level" : "the keys of [" + path_ + "]";
      fail(file_, n.source(), key(k.str()), "unknown key", render(n),
           (list.empty() ? where + ": none" : where + ": " + list) + " (docs/scenario.md)",
           nearest ? key(*nearest) : std::string());
    }
  }

private:
  const toml::table& t_;
  std::string path_;
  const std::string& file_;
  std::vector<std::string>* warnings_;
  std::set<std::string> seen_;
  std::vector<std::string> asked_; ///< seen_ in the order asked: the schema's
};

inline const Reader::Check positive = [](double v) { return std::isfinite(v) && v > 0.0; };
inline const Reader::Check nonNegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
inline const Reader::Check finite = [](double v) { return std::isfinite(v); };

inline std::string indexed(const std::string& k, std::size_t i) {
  return k + "[" + std::to_string(i) + "]";
}

/// Calls f; a core InvalidArgument becomes a ScenarioError located at the reader's table.
template <class F>
void coreCheck(const Reader& r, const std::string& key, F&& f) {
  try {
    f();
  } catch (const ScenarioError&) {
    throw;
  } catch (const InvalidArgument& e) {
    fail(r.file(), r.source(), key, e.what());
  }
}

// ------------------------------------------------------------------ echo

/// Writes TOML by hand: sections in the documented order, numbers in the shortest form that
/// reads back to the same double.
struct TomlWriter {
  std::ostringstream out;

  static std::string num(double v) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    std::string s(buf, res.ptr);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
  }
  static std::string quote(const std::string& v) { return quotedString(v); }
  void section(const char* header) { out << "\n" << header << "\n"; }
  void kv(const char* k, double v) { out << k << " = " << num(v) << "\n"; }
  void kv(const char* k, const std::string& v) { out << k << " = " << quote(v) << "\n"; }
  void kv(const char* k, const Vec3& v) {
    out << k << " = [" << num(v.x) << ", " << num(v.y) << ", " << num(v.z) << "]\n";
  }
  void kvInt(const char* k, std::int64_t v) { out << k << " = " << v << "\n"; }
  void kvBool(const char* k, bool v) { out << k << " = " << (v ? "true" : "false") << "\n"; }
};

// ------------------------------------------------------------------ fields

/// The accessor of a member: mem(&Species::density)(sp) is sp.density.
template <class T, class M>
auto mem(M T::*p) {
  return [p](T& t) -> M& { return t.*p; };
}

/// One key of a table of T, declared once: how it is read (with its messages), echoed and
/// documented. The default is whatever T's default member initialisers hold: read() starts
/// from the object's current value and the documentation from T{}.
template <class T>
struct Field {
  KeyDoc doc;
  std::function<void(Reader&, T&)> read;
  std::function<void(TomlWriter&, const T&)> write;
  std::vector<KeyDoc> optionKeys; ///< a choice: its options' keys (documented after it)
};

/// f acting on the part of an Outer that in(outer) returns.
template <class Outer, class Inner, class In>
Field<Outer> project(const Field<Inner>& f, In in) {
  return {f.doc, [r = f.read, in](Reader& rd, Outer& o) { r(rd, in(o)); },
          [w = f.write, in](TomlWriter& tw, const Outer& o) { w(tw, in(const_cast<Outer&>(o))); },
          f.optionKeys};
}

/// Fields of T read in order, then the keys nobody read are refused.
template <class T>
void readFields(Reader& r, T& t, const std::vector<Field<T>>& fields) {
  for (const Field<T>& f : fields) f.read(r, t);
}
template <class T>
void writeFields(TomlWriter& w, const T& t, const std::vector<Field<T>>& fields) {
  for (const Field<T>& f : fields) f.write(w, t);
}
template <class T>
std::vector<KeyDoc> docsOf(const std::vector<Field<T>>& fields) {
  std::vector<KeyDoc> out;
  for (const Field<T>& f : fields) {
    out.push_back(f.doc);
    out.insert(out.end(), f.optionKeys.begin(), f.optionKeys.end());
  }
  return out;
}

inline std::string vecText(const Vec3& v) {
  return "[" + TomlWriter::num(v.x) + ", " + TomlWriter::num(v.y) + ", " + TomlWriter::num(v.z) +
         "]";
}

/// What a field's documentation says besides its reading.
struct Doc {
  std::string unit = "-";
  std::string meaning;
  std::string defaultText = {}; ///< empty: the C++ default (T{})
};

/// A number whose range depends on keys read before it: ok(t, v) (dt_max >= dt0).
template <class T, class Acc>
Field<T> numberIn(std::string key, Acc acc, std::function<bool(const T&, double)> ok,
                  std::string accepted, Doc d, bool required = false) {
  Field<T> f;
  T def{};
  f.doc = {key,
           d.unit,
           !d.defaultText.empty() ? d.defaultText
                                  : (required ? "*required*" : TomlWriter::num(acc(def))),
           accepted,
           d.meaning,
           {}};
  f.read = [=](Reader& r, T& t) {
    auto& v = acc(t);
    v = r.number(
        key, required ? std::nullopt : std::optional<double>(v), [&](double x) { return ok(t, x); },
        accepted, d.unit);
  };
  f.write = [=](TomlWriter& w, const T& t) { w.kv(key.c_str(), acc(const_cast<T&>(t))); };
  return f;
}

/// A number; acc(t) gives the double it sets. required: no default.
template <class T, class Acc>
Field<T> number(std::string key, Acc acc, Reader::Check ok, std::string accepted, Doc d,
                bool required = false) {
  return numberIn<T>(
      std::move(key), acc, [ok](const T&, double v) { return ok(v); }, std::move(accepted),
      std::move(d), required);
}

/// An integer in [lo, hi], stored in whatever integral type acc(t) gives.
template <class T, class Acc>
Field<T> integer(std::string key, Acc acc, std::int64_t lo, std::int64_t hi, Doc d,
                 bool required = false) {
  Field<T> f;
  T def{};
  f.doc = {key,
           d.unit,
           !d.defaultText.empty()
               ? d.defaultText
               : (required ? "*required*" : std::to_string(static_cast<std::int64_t>(acc(def)))),
           "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
           d.meaning,
           {}};
  f.read = [=](Reader& r, T& t) {
    auto& v = acc(t);
    using V = std::remove_reference_t<decltype(v)>;
    v = static_cast<V>(r.integer(
        key, required ? std::nullopt : std::optional<std::int64_t>(static_cast<std::int64_t>(v)),
        lo, hi));
  };
  f.write = [=](TomlWriter& w, const T& t) {
    w.kvInt(key.c_str(), static_cast<std::int64_t>(acc(const_cast<T&>(t))));
  };
  return f;
}

template <class T, class Acc>
Field<T> boolean(std::string key, Acc acc, Doc d) {
  Field<T> f;
  T def{};
  f.doc = {key,
           d.unit,
           d.defaultText.empty() ? (acc(def) ? "true" : "false") : d.defaultText,
           "true or false",
           d.meaning,
           {}};
  f.read = [=](Reader& r, T& t) { acc(t) = r.boolean(key, acc(t)); };
  f.write = [=](TomlWriter& w, const T& t) { w.kvBool(key.c_str(), acc(const_cast<T&>(t))); };
  return f;
}

/// Three numbers, each finite; accepted adds to "an array of 3 numbers, ".
template <class T, class Acc>
Field<T> vec(std::string key, Acc acc, Doc d, bool required = false,
             std::string accepted = "finite") {
  Field<T> f;
  T def{};
  f.doc = {key,
           d.unit,
           !d.defaultText.empty() ? d.defaultText : (required ? "*required*" : vecText(acc(def))),
           "an array of 3 numbers, " + accepted,
           d.meaning,
           {}};
  f.read = [=](Reader& r, T& t) {
    Vec3& v = acc(t);
    v = r.vec(key, required ? std::nullopt : std::optional<Vec3>(v), accepted);
  };
  f.write = [=](TomlWriter& w, const T& t) { w.kv(key.c_str(), acc(const_cast<T&>(t))); };
  return f;
}

/// A string; required, or with the default acc(T{}).
template <class T, class Acc>
Field<T> string(std::string key, Acc acc, Doc d, bool required,
                std::string accepted = "a non-empty string") {
  Field<T> f;
  T def{};
  f.doc = {key,
           d.unit,
           !d.defaultText.empty() ? d.defaultText
                                  : (required ? "*required*" : quotedString(acc(def))),
           accepted,
           d.meaning,
           {}};
  f.read = [=](Reader& r, T& t) {
    std::string& v = acc(t);
    v = r.string(key, required ? std::nullopt : std::optional<std::string>(v), accepted);
  };
  f.write = [=](TomlWriter& w, const T& t) { w.kv(key.c_str(), acc(const_cast<T&>(t))); };
  return f;
}

inline std::string quotedList(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t k = 0; k < names.size(); ++k) s += (k ? ", \"" : "\"") + names[k] + "\"";
  return s;
}

/// An enum value by its registered name.
template <class T, class E, class Acc>
Field<T> named(std::string key, Acc acc, const Names<E>& names, Doc d) {
  Field<T> f;
  T def{};
  std::vector<std::string> list;
  for (const auto& [n, e] : names) list.emplace_back(n);
  f.doc = {key,
           d.unit,
           d.defaultText.empty() ? "\"" + nameOf(names, acc(def)) + "\"" : d.defaultText,
           quotedList(list),
           d.meaning,
           {}};
  f.read = [=, &names](Reader& r, T& t) { acc(t) = r.choice(key, acc(t), names); };
  f.write = [=, &names](TomlWriter& w, const T& t) {
    w.kv(key.c_str(), nameOf(names, acc(const_cast<T&>(t))));
  };
  return f;
}

/// A key with its own reading (a derived default, a value of two types).
template <class T>
Field<T> custom(KeyDoc doc, std::function<void(Reader&, T&)> read,
                std::function<void(TomlWriter&, const T&)> write) {
  return {std::move(doc), std::move(read), std::move(write), {}};
}

// ------------------------------------------------------------------ options

/// One registered choice of a law or an option, held in a V (a law's std::variant, or the
/// struct an option lives in): its name, how to tell it is chosen, how to choose it (the
/// alternative's defaults) and the keys that apply only to it.
template <class V>
struct Option {
  std::string name;
  std::string meaning;
  std::function<bool(const V&)> holds;
  std::function<void(V&)> select;
  std::vector<Field<V>> keys;
};

/// The variant V's alternative Alt under `name`, with Alt's keys: Field<Alt>s reading Alt's
/// members, its default member initialisers the defaults.
template <class V, class Alt>
Option<V> alternative(std::string name, std::string meaning, std::vector<Field<Alt>> keys = {}) {
  Option<V> o{std::move(name),
              std::move(meaning),
              [](const V& v) { return std::holds_alternative<Alt>(v); },
              [](V& v) { v = Alt{}; },
              {}};
  for (const Field<Alt>& k : keys)
    o.keys.push_back(project<V>(k, [](V& v) -> Alt& { return std::get<Alt>(v); }));
  return o;
}

/// The key that chooses one of `options` (by name), followed by the chosen option's keys.
/// The keys of another option are refused, naming the option they belong to; when the
/// choice itself came from --set and they from the file, they are dropped with a warning
/// (switching a law from the command line keeps what the new one uses).
template <class T, class V, class Acc>
Field<T> choice(std::string key, Acc acc, const std::vector<Option<V>>& options, Doc d) {
  Field<T> f;
  T def{};
  std::vector<std::string> list;
  std::string defName;
  for (const Option<V>& o : options) {
    list.push_back(o.name);
    if (o.holds(acc(def))) defName = o.name;
  }
  std::string meaning = d.meaning;
  for (const Option<V>& o : options)
    if (!o.meaning.empty()) meaning += (meaning.empty() ? "`" : "; `") + o.name + "`: " + o.meaning;
  f.doc = {key,
           d.unit,
           d.defaultText.empty() ? "\"" + defName + "\"" : d.defaultText,
           quotedList(list),
           meaning,
           {}};
  for (const Option<V>& o : options)
    for (const Field<V>& k : o.keys) {
      KeyDoc kd = k.doc;
      kd.when = key + " = \"" + o.name + "\"";
      f.optionKeys.push_back(kd);
    }
  std::string accepted = "one of";
  for (std::size_t k = 0; k < list.size(); ++k)
    accepted += (k == 0 ? " \"" : ", \"") + list[k] + "\"";
  f.read = [=, &options](Reader& r, T& t) {
    V& v = acc(t);
    const Option<V>* chosen = nullptr;
    for (const Option<V>& o : options)
      if (o.holds(v)) chosen = &o;
    const toml::node* n = r.get(key);
    if (n) {
      const auto s = n->as_string();
      if (!s) r.bad(*n, key, "wrong type (expected a string)", accepted);
      chosen = nullptr;
      for (const Option<V>& o : options)
        if (o.name == s->get()) chosen = &o;
      if (!chosen) r.bad(*n, key, "unknown value", accepted, quoted(nearestName(s->get(), list)));
      chosen->select(v);
    }
    if (!chosen) throw std::logic_error("io::schema: " + r.key(key) + ": no registered option");
    for (const Field<V>& k : chosen->keys) k.read(r, v);
    auto usedByChosen = [&](const std::string& k) {
      for (const Field<V>& c : chosen->keys)
        if (c.doc.key == k) return true;
      return false;
    };
    const auto& path = n ? n->source().path : nullptr;
    const bool switchedBySet = path && isOverrideSource(*path);
    std::vector<std::string> dropped, owners; // the keys, the options they belong to
    for (const Option<V>& o : options) {
      if (&o == chosen) continue;
      for (const Field<V>& k : o.keys) {
        const std::string& name = k.doc.key;
        if (usedByChosen(name) || !r.has(name) || r.seen(name)) continue;
        const toml::node* kn = r.get(name);
        const auto& kp = kn->source().path;
        if (switchedBySet && !(kp && isOverrideSource(*kp))) {
          dropped.push_back(r.key(name));
          if (std::find(owners.begin(), owners.end(), o.name) == owners.end())
            owners.push_back(o.name);
          continue;
        }
        std::vector<std::string> own;
        for (const Field<V>& c : chosen->keys) own.push_back(c.doc.key);
        r.bad(*kn, name, "unknown key",
              "it applies only when " + r.key(key) + " = \"" + o.name + "\"; with \"" +
                  chosen->name + "\" the keys are " +
                  (own.empty() ? std::string("none") : quotedList(own)) +
                  " (see docs/scenario.md)");
      }
    }
    if (!dropped.empty()) {
      std::string w = *path + ": " + r.key(key) + " = \"" + chosen->name + "\" drops";
      for (std::size_t k = 0; k < dropped.size(); ++k) w += (k ? ", " : " ") + dropped[k];
      w += " (keys of " + quotedList(owners) + " in the file, which do not apply to \"" +
           chosen->name + "\")";
      r.warn(w);
    }
  };
  f.write = [=, &options](TomlWriter& w, const T& t) {
    const V& v = acc(const_cast<T&>(t));
    for (const Option<V>& o : options)
      if (o.holds(v)) {
        w.kv(key.c_str(), o.name);
        for (const Field<V>& k : o.keys) k.write(w, v);
        return;
      }
    throw std::logic_error("io::schema: " + key + ": the value has no registered option");
  };
  return f;
}

} // namespace electrodem::io::schema
