#include "include_graph.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace fixlag::layering {
namespace {

// The library's modules, bottom up; each may have public headers in
// <module>/include/. The other folders have private files only.
const std::vector<std::string> kLibrary = {"common", "core", "kernels", "factors", "io", "plugins", "gnss", "eval"};

bool isLibrary(const std::string& m) { return std::find(kLibrary.begin(), kLibrary.end(), m) != kLibrary.end(); }

// include/ at the root holds the umbrella header <fixlag/fixlag.hpp>: the
// library proper (target fixlag::fixlag), every module below eval, in one include.
const std::string kUmbrella = "include";
const std::vector<std::string> kBelowEval = {"common", "core", "kernels", "factors", "io", "plugins", "gnss"};

// The table: which modules' public headers a module may include (its own
// always). core's one header from common is checked apart (kCoreFromCommon).
const std::map<std::string, std::set<std::string>>& allowedModules() {
  static const std::map<std::string, std::set<std::string>> table = [] {
    std::map<std::string, std::set<std::string>> t;
    t["common"] = {};
    t["core"] = {"common"};
    t["kernels"] = {"core", "common"};
    t["factors"] = {"core", "common"};
    t["plugins"] = {"kernels", "core", "common"};
    t["io"] = {"common"};
    t["gnss"] = {"core", "kernels", "factors", "plugins", "io", "common"};
    t["eval"] = {kBelowEval.begin(), kBelowEval.end()};
    t["eval"].insert(kUmbrella);
    t[kUmbrella] = {kBelowEval.begin(), kBelowEval.end()};
    t["apps"] = {kLibrary.begin(), kLibrary.end()};
    t["apps"].insert(kUmbrella);
    t["bench"] = t["apps"];
    t["bench"].insert({"tests", "examples"});  // (neither has public headers)
    t["examples"] = {kBelowEval.begin(), kBelowEval.end()};
    t["examples"].insert(kUmbrella);
    t["tests"] = t["apps"];
    t["tests"].insert({"bench", "examples", "apps"});  // apps: only tests/apps, by the private-header rule
    return t;
  }();
  return table;
}

// core knows no GNSS, files, plug-ins or CLI: of common it uses the error convention only.
const std::string kCoreFromCommon = "common/include/fixlag/common/status.hpp";

std::string joinSet(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : ", ") + x;
  return out.empty() ? "nothing of ours" : out;
}

bool isSource(const fs::path& p) {
  static const std::set<std::string> ext = {".h", ".hh", ".hpp", ".hxx", ".c", ".cc", ".cpp", ".cxx", ".ipp", ".inl"};
  return ext.count(p.extension().string()) > 0;
}

std::string generic(const fs::path& p) { return p.lexically_normal().generic_string(); }

std::string firstComponent(const std::string& rel) { return rel.substr(0, rel.find('/')); }

/// The second path component ("include" for a public header, the tested module under tests/).
std::string secondComponent(const std::string& rel) {
  const auto a = rel.find('/');
  if (a == std::string::npos) return {};
  const auto b = rel.find('/', a + 1);
  return b == std::string::npos ? std::string() : rel.substr(a + 1, b - a - 1);
}

bool isPublic(const std::string& rel) {
  const std::string m = firstComponent(rel);
  return m == kUmbrella || (isLibrary(m) && secondComponent(rel) == "include");
}

// One pass over a file's text: which lines begin outside comments and
// literals (only those can hold a directive), and the text with comments and
// literals blanked (for the process-call search). Newlines are kept.
struct Lexed {
  std::vector<bool> line_starts_in_code;
  std::string bare;
};

Lexed lex(const std::string& text) {
  enum class S { kCode, kLineComment, kBlockComment, kString, kChar, kRaw };
  Lexed out;
  out.bare.reserve(text.size());
  S s = S::kCode;
  std::string raw_end;  // ")delim\"" of the raw string being read
  out.line_starts_in_code.push_back(true);
  auto ident = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const char next = i + 1 < text.size() ? text[i + 1] : '\0';
    if (c == '\n') {
      if (s == S::kLineComment) s = S::kCode;
      out.bare += '\n';
      out.line_starts_in_code.push_back(s == S::kCode);
      continue;
    }
    switch (s) {
      case S::kCode:
        if (c == '/' && next == '/') {
          s = S::kLineComment;
          out.bare += ' ';
        } else if (c == '/' && next == '*') {
          s = S::kBlockComment;
          out.bare += "  ";
          ++i;
        } else if (c == '"' && i > 0 && text[i - 1] == 'R' && (i < 2 || !ident(text[i - 2]) ||
                                                               text[i - 2] == 'u' || text[i - 2] == 'L' ||
                                                               text[i - 2] == 'U' || text[i - 2] == '8')) {
          const auto open = text.find('(', i + 1);
          if (open == std::string::npos) {
            out.bare += c;
            break;
          }
          raw_end = ")" + text.substr(i + 1, open - i - 1) + "\"";
          s = S::kRaw;
          out.bare += ' ';
        } else if (c == '"') {
          s = S::kString;
          out.bare += ' ';
        } else if (c == '\'' && !(i > 0 && std::isxdigit(static_cast<unsigned char>(text[i - 1])) &&
                                  std::isxdigit(static_cast<unsigned char>(next)))) {  // not 1'000
          s = S::kChar;
          out.bare += ' ';
        } else {
          out.bare += c;
        }
        break;
      case S::kLineComment:
        out.bare += ' ';
        break;
      case S::kBlockComment:
        out.bare += ' ';
        if (c == '*' && next == '/') {
          s = S::kCode;
          out.bare += ' ';
          ++i;
        }
        break;
      case S::kString:
      case S::kChar:
        out.bare += ' ';
        if (c == '\\' && next != '\n' && next != '\0') {
          out.bare += ' ';
          ++i;
        } else if ((s == S::kString && c == '"') || (s == S::kChar && c == '\'')) {
          s = S::kCode;
        }
        break;
      case S::kRaw:
        out.bare += ' ';
        if (text.compare(i, raw_end.size(), raw_end) == 0) {
          out.bare.append(raw_end.size() - 1, ' ');
          i += raw_end.size() - 1;
          s = S::kCode;
        }
        break;
    }
  }
  return out;
}

struct Include {
  int line = 0;
  std::string spec;
  bool quoted = false;
};

struct SourceFile {
  std::string rel;
  std::vector<Include> includes;
  Lexed lexed;
};

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// `#include "x"` or `#include <x>` (spaces allowed around `#` and before the
// name): the name and whether it is quoted. Hand-written rather than
// std::regex, which GCC 12 warns about under -O1 with sanitizers.
bool parseIncludeDirective(const std::string& line, std::string& path, bool& quoted) {
  std::size_t i = 0;
  auto skipBlanks = [&] { while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i; };
  skipBlanks();
  if (i >= line.size() || line[i] != '#') return false;
  ++i;
  skipBlanks();
  if (line.compare(i, 7, "include") != 0) return false;
  i += 7;
  skipBlanks();
  if (i >= line.size() || (line[i] != '"' && line[i] != '<')) return false;
  quoted = line[i] == '"';
  const std::size_t end = line.find(quoted ? '"' : '>', i + 1);
  if (end == std::string::npos || end == i + 1) return false;
  path = line.substr(i + 1, end - i - 1);
  return true;
}

SourceFile readSource(const fs::path& root, const fs::path& file) {
  SourceFile f;
  f.rel = generic(fs::relative(file, root));
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  f.lexed = lex(text);
  const auto lines = splitLines(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i < f.lexed.line_starts_in_code.size() && !f.lexed.line_starts_in_code[i]) continue;
    std::string path;
    bool quoted = false;
    if (parseIncludeDirective(lines[i], path, quoted)) f.includes.push_back({static_cast<int>(i) + 1, path, quoted});
  }
  return f;
}

// What an include names: a file of the tree (rel path), or nothing of ours.
struct Target {
  std::string rel;  ///< empty: not ours
  std::string problem;  ///< set when the include names ours but cannot be resolved
};

class Resolver {
 public:
  Resolver(fs::path root, const std::vector<SourceFile>& files) : root_(std::move(root)) {
    for (const auto& f : files) files_.insert(f.rel);
  }

  Target resolve(const SourceFile& from, const Include& inc) const {
    // 1. Beside the including file (quoted includes).
    if (inc.quoted) {
      const std::string beside = generic(fs::path(from.rel).parent_path() / inc.spec);
      if (files_.count(beside)) return {beside, {}};
    }
    // 2. A module's public include directory, or the umbrella's.
    for (const auto& m : kLibrary) {
      const std::string pub = generic(fs::path(m) / "include" / inc.spec);
      if (files_.count(pub)) return {pub, {}};
    }
    if (const std::string pub = generic(fs::path(kUmbrella) / inc.spec); files_.count(pub)) return {pub, {}};
    // 3. fixlag/<module>/...: that module's public header, even if the file is missing.
    if (inc.spec.rfind("fixlag/", 0) == 0) {
      const std::string rest = inc.spec.substr(7);
      const auto slash = rest.find('/');
      if (slash == std::string::npos) return {{}, "a fixlag header that no module's include/ holds"};
      const std::string m = rest.substr(0, slash);
      if (!isLibrary(m)) return {{}, "there is no module '" + m + "' with public headers"};
      return {m + "/include/" + inc.spec, {}};
    }
    // 4. Another include directory of the build (apps/, tests/core/): the one
    //    file of the tree whose path ends with the include.
    std::vector<std::string> matches;
    for (const auto& f : files_)
      if (f == inc.spec || (f.size() > inc.spec.size() && f.compare(f.size() - inc.spec.size(), inc.spec.size(),
                                                                     inc.spec) == 0 &&
                            f[f.size() - inc.spec.size() - 1] == '/'))
        matches.push_back(f);
    if (matches.size() == 1) return {matches.front(), {}};
    if (matches.size() > 1) {
      std::string list;
      for (const auto& m : matches) list += (list.empty() ? "" : ", ") + m;
      return {{}, "names several files of the tree (" + list + ")"};
    }
    return {};  // a system or third-party header
  }

 private:
  fs::path root_;
  std::set<std::string> files_;
};

// The verdict on one resolved edge; empty when it is allowed.
std::string judge(const std::string& from_rel, const std::string& to_rel) {
  const std::string from = firstComponent(from_rel), to = firstComponent(to_rel);
  const bool to_public = isPublic(to_rel);
  if (isPublic(from_rel) && !to_public && (isLibrary(to) || to == kUmbrella))
    return "a public header may not include a private one (" + to_rel + " is not installed)";
  if (from == to) return {};
  if (!to_public) {
    // A module's private files: its own and its own tests' only.
    if (from == "tests" && secondComponent(from_rel) == to) return {};
    return to_rel + " is private to " + to + (isLibrary(to) || to == "apps" ? " (and tests/" + to + ")" : "");
  }
  const auto& table = allowedModules();
  const auto it = table.find(from);
  if (it == table.end()) return "unknown module '" + from + "'";
  if (!it->second.count(to)) return from + " may include " + joinSet(it->second);
  if (from == "core" && to == "common" && to_rel != kCoreFromCommon)
    return "core may include only fixlag/common/status.hpp of common";
  return {};
}

std::vector<std::string> findCycles(const std::map<std::string, std::map<std::string, std::string>>& edges) {
  // Tarjan's strongly connected components; a cycle is reported per component.
  std::set<std::string> nodes;
  for (const auto& [a, outs] : edges) {
    nodes.insert(a);
    for (const auto& [b, where] : outs) nodes.insert(b);
  }
  std::map<std::string, int> index, low;
  std::set<std::string> on_stack;
  std::vector<std::string> stack;
  std::vector<std::vector<std::string>> components;
  int counter = 0;
  std::function<void(const std::string&)> visit = [&](const std::string& v) {
    index[v] = low[v] = counter++;
    stack.push_back(v);
    on_stack.insert(v);
    if (const auto it = edges.find(v); it != edges.end())
      for (const auto& [w, where] : it->second) {
        if (!index.count(w)) {
          visit(w);
          low[v] = std::min(low[v], low[w]);
        } else if (on_stack.count(w)) {
          low[v] = std::min(low[v], index[w]);
        }
      }
    if (low[v] == index[v]) {
      std::vector<std::string> comp;
      std::string w;
      do {
        w = stack.back();
        stack.pop_back();
        on_stack.erase(w);
        comp.push_back(w);
      } while (w != v);
      if (comp.size() > 1) components.push_back(comp);
    }
  };
  for (const auto& n : nodes)
    if (!index.count(n)) visit(n);

  std::vector<std::string> cycles;
  for (auto comp : components) {
    std::sort(comp.begin(), comp.end());
    const std::set<std::string> in(comp.begin(), comp.end());
    // A shortest way back to the first node, within the component (breadth first).
    const std::string start = comp.front();
    std::map<std::string, std::string> parent;
    std::vector<std::string> queue = {start};
    std::string last;
    for (std::size_t q = 0; q < queue.size() && last.empty(); ++q) {
      for (const auto& [w, where] : edges.at(queue[q])) {
        if (!in.count(w)) continue;
        if (w == start) {
          last = queue[q];
          break;
        }
        if (!parent.count(w)) {
          parent[w] = queue[q];
          queue.push_back(w);
        }
      }
    }
    std::vector<std::string> path = {start};
    for (std::string v = last; v != start; v = parent.at(v)) path.insert(path.begin() + 1, v);
    std::string text;
    for (std::size_t i = 0; i < path.size(); ++i) text += path[i] + " -> ";
    text += start + " (";
    for (std::size_t i = 0; i < path.size(); ++i) {
      const std::string& to = i + 1 < path.size() ? path[i + 1] : start;
      text += (i ? "; " : "") + edges.at(path[i]).at(to);
    }
    cycles.push_back(text + ")");
  }
  return cycles;
}

std::vector<ProcessCall> findProcessCalls(const SourceFile& f) {
  // A call of one of these: the name not preceded by an identifier
  // character, `.` or `>` (a member), then `(` after optional blanks.
  static const char* const kNames[] = {"system", "popen",  "fork",    "vfork",   "execl",       "execlp",
                                       "execle", "execv",  "execve",  "execvp",  "execvpe",     "fexecve",
                                       "posix_spawn", "posix_spawnp"};
  auto isWordChar = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::vector<ProcessCall> calls;
  const auto lines = splitLines(f.lexed.bare);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.find_first_not_of(" \t") != std::string::npos && l[l.find_first_not_of(" \t")] == '#') continue;
    for (std::size_t p = 0; p < l.size(); ++p) {
      if (!isWordChar(l[p]) || (p > 0 && (isWordChar(l[p - 1]) || l[p - 1] == '.' || l[p - 1] == '>'))) continue;
      std::size_t q = p;
      while (q < l.size() && isWordChar(l[q])) ++q;
      const std::string word = l.substr(p, q - p);
      while (q < l.size() && (l[q] == ' ' || l[q] == '\t')) ++q;
      if (q < l.size() && l[q] == '(')
        for (const char* name : kNames)
          if (word == name) calls.push_back({f.rel, static_cast<int>(i) + 1, word});
      p = q > p ? q - 1 : p;
    }
  }
  return calls;
}

}  // namespace

std::string Violation::toString() const {
  return file + ":" + std::to_string(line) + ": " + from + " -> " + (to.empty() ? "?" : to) + ": #include \"" +
         include + "\": " + why;
}

std::string ProcessCall::toString() const { return file + ":" + std::to_string(line) + ": " + function + "("; }

const std::vector<std::string>& moduleFolders() {
  static const std::vector<std::string> folders = [] {
    std::vector<std::string> f = kLibrary;
    f.insert(f.end(), {kUmbrella, "apps", "bench", "tests", "examples"});
    return f;
  }();
  return folders;
}

Report checkTree(const fs::path& root) {
  Report report;
  std::vector<SourceFile> files;
  for (const auto& m : moduleFolders()) {
    const fs::path dir = root / m;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> paths;
    for (fs::recursive_directory_iterator it(dir, ec), end; it != end && !ec; it.increment(ec))
      if (it->is_regular_file(ec) && isSource(it->path())) paths.push_back(it->path());
    std::sort(paths.begin(), paths.end());
    if (!paths.empty()) report.modules_seen.push_back(m);
    for (const auto& p : paths) files.push_back(readSource(root, p));
  }
  report.files = files.size();

  const Resolver resolver(root, files);
  // from module -> to module -> one include that makes the edge, for the cycle report
  std::map<std::string, std::map<std::string, std::string>> edges;
  for (const auto& f : files) {
    const std::string from = firstComponent(f.rel);
    for (const auto& inc : f.includes) {
      const Target t = resolver.resolve(f, inc);
      if (!t.problem.empty()) {
        report.violations.push_back({f.rel, inc.line, inc.spec, from, {}, t.problem});
        continue;
      }
      if (t.rel.empty()) continue;
      ++report.includes;
      const std::string to = firstComponent(t.rel);
      if (to != from) edges[from].emplace(to, f.rel + ":" + std::to_string(inc.line) + " includes " + inc.spec);
      const std::string why = judge(f.rel, t.rel);
      if (!why.empty()) report.violations.push_back({f.rel, inc.line, inc.spec, from, to, why});
    }
    const auto calls = findProcessCalls(f);
    report.process_calls.insert(report.process_calls.end(), calls.begin(), calls.end());
  }
  report.cycles = findCycles(edges);
  return report;
}

}  // namespace fixlag::layering
