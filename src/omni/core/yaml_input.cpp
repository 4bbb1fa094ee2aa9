#include "omni/core/yaml_input.hpp"

#include <yaml-cpp/eventhandler.h>

#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni {
namespace {

// Counts nodes (aliases expanded), tracks depth and the keys of each open mapping.
class Precheck : public YAML::EventHandler {
 public:
  Precheck(const std::string& file, std::size_t max_nodes) : file_(file), max_nodes_(max_nodes) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    node(mark, 1, nullptr);
    if (anchor) sizes_[anchor] = 1;
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    if (open_anchors_.count(anchor))
      fail(mark, "no alias inside the node its anchor names", "a recursive alias");
    const auto it = sizes_.find(anchor);
    node(mark, it == sizes_.end() ? 1 : it->second, nullptr);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string& value) override {
    node(mark, 1, &value);
    if (anchor) sizes_[anchor] = 1;
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    open(mark, anchor, false);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    open(mark, anchor, true);
  }
  void OnMapEnd() override { close(); }

 private:
  struct Open {
    bool map;
    YAML::anchor_t anchor;
    std::size_t count_at_start;
    bool next_is_key = true;
    std::set<std::string> keys;
  };

  [[noreturn]] void fail(const YAML::Mark& mark, const std::string& expected,
                         const std::string& got) const {
    throw Error(file_ + ":" + std::to_string(mark.line + 1), "", expected, got);
  }

  // A node of `size` nodes (after expansion) at mark; key_text is its text when a scalar.
  void node(const YAML::Mark& mark, std::size_t size, const std::string* key_text) {
    count_ += size;
    if (count_ > max_nodes_)
      fail(mark, "at most " + std::to_string(max_nodes_) + " YAML nodes (aliases expanded)",
           "more (a list too long or an alias bomb)");
    if (stack_.empty() || !stack_.back().map) return;
    Open& parent = stack_.back();
    const bool is_key = parent.next_is_key;
    parent.next_is_key = !parent.next_is_key;
    if (is_key && key_text && !parent.keys.insert(*key_text).second)
      fail(mark, "each key once in a mapping",
           quote_for_message(*key_text) + " a second time");
  }

  void open(const YAML::Mark& mark, YAML::anchor_t anchor, bool map) {
    const std::size_t start = count_;
    node(mark, 1, nullptr);
    if (int(stack_.size()) >= limits::kMaxNestingDepth)
      fail(mark, "nesting of at most " + std::to_string(limits::kMaxNestingDepth) + " levels",
           "deeper nesting");
    stack_.push_back(Open{map, anchor, start, true, {}});
    if (anchor) open_anchors_.insert(anchor);
  }

  void close() {
    const Open o = std::move(stack_.back());
    stack_.pop_back();
    if (o.anchor) {
      open_anchors_.erase(o.anchor);
      sizes_[o.anchor] = count_ - o.count_at_start;
    }
  }

  const std::string& file_;
  std::size_t max_nodes_;
  std::size_t count_ = 0;
  std::vector<Open> stack_;
  std::unordered_map<YAML::anchor_t, std::size_t> sizes_;
  std::unordered_set<YAML::anchor_t> open_anchors_;
};

// Stops the parser at the start of a document, keeping its position.
struct SecondDocument : YAML::EventHandler {
  struct Stop {};
  YAML::Mark mark;
  void OnDocumentStart(const YAML::Mark& m) override {
    mark = m;
    throw Stop{};
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

std::string where(const std::string& file, const YAML::Mark& mark) {
  return mark.line >= 0 ? file + ":" + std::to_string(mark.line + 1) : file;
}

}  // namespace

namespace {
void precheck(const std::string& text, const std::string& file, std::size_t max_nodes) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  Precheck check(file, max_nodes);
  if (parser.HandleNextDocument(check)) {
    // A second document is an error (the readers would ignore it); its start is enough.
    SecondDocument second;
    try {
      parser.HandleNextDocument(second);
    } catch (const SecondDocument::Stop&) {
      throw Error(where(file, second.mark), "", "a single YAML document", "a second one");
    }
  }
}
}  // namespace

YAML::Node parse_yaml(const std::string& text, const std::string& file) {
  try {
    precheck(text, file, limits::kMaxYamlNodes);
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(where(file, e.mark), "", "valid YAML", truncate_for_message(e.msg));
  }
}

void check_yaml_text(const std::string& text, const std::string& file, std::size_t max_nodes) {
  try {
    if (text.rfind("%YAML:", 0) == 0) {
      std::string yaml = text;
      yaml[5] = ' ';
      precheck(yaml, file, max_nodes);
    } else {
      precheck(text, file, max_nodes);
    }
  } catch (const YAML::Exception& e) {
    throw Error(where(file, e.mark), "", "valid YAML", truncate_for_message(e.msg));
  }
}

YAML::Node load_yaml_path(const std::string& path, const std::string& expected) {
  return parse_yaml(read_text_file(path, expected, limits::kMaxConfigBytes), path);
}

}  // namespace omni
