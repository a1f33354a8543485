// SPDX-License-Identifier: BSD-3-Clause
//! \file tree.cpp
//! \brief DeckError, YAML text -> DNode tree, and `--set key.path=value` overrides.

#include "deck/deck_internal.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <sstream>

namespace amalgam {

namespace {
std::string composeWhat(const std::string& file, int line, int column, const std::string& message,
                        const std::string& override_text) {
    std::ostringstream os;
    if (!override_text.empty())
        os << "command line --set '" << override_text << "'";
    else if (line > 0)
        os << file << ':' << line << ':' << column;
    else
        os << file;
    os << ": error: " << message;
    return os.str();
}
} // namespace

DeckError::DeckError(std::string file_, int line_, int column_, std::string key_path_,
                     std::string message_, std::string override_text_)
    : std::runtime_error(composeWhat(file_, line_, column_, message_, override_text_)),
      file(std::move(file_)), line(line_), column(column_), key_path(std::move(key_path_)),
      message(std::move(message_)), override_text(std::move(override_text_)) {}

namespace deck {

void Context::fail(const Mark& where, const std::string& key_path, const std::string& message) const {
    if (where.origin >= 0 && where.origin < static_cast<int>(overrides.size()))
        throw DeckError(file, 0, 0, key_path, message, overrides[where.origin]);
    throw DeckError(file, where.line, where.column, key_path, message);
}

namespace {

Mark markOf(const YAML::Mark& m, int origin) {
    if (origin >= 0) return Mark{0, 0, origin};
    if (m.is_null()) return Mark{0, 0, -1};
    return Mark{m.line + 1, m.column + 1, -1};
}

DNode convert(const Context& ctx, const YAML::Node& n, int origin, const std::string& path) {
    DNode d;
    d.mark = markOf(n.Mark(), origin);
    switch (n.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
        d.type = DNode::Type::Null;
        break;
    case YAML::NodeType::Scalar:
        d.type = DNode::Type::Scalar;
        d.scalar = n.Scalar();
        d.quoted = n.Tag() == "!" || n.Tag() == "tag:yaml.org,2002:str";
        break;
    case YAML::NodeType::Sequence: {
        d.type = DNode::Type::Seq;
        std::size_t i = 0;
        for (const auto& item : n) {
            d.seq.push_back(convert(ctx, item, origin, path + "[" + std::to_string(i) + "]"));
            ++i;
        }
        break;
    }
    case YAML::NodeType::Map:
        d.type = DNode::Type::Map;
        for (auto it = n.begin(); it != n.end(); ++it) {
            const Mark km = markOf(it->first.Mark(), origin);
            if (!it->first.IsScalar())
                ctx.fail(km, path, "keys must be plain names, not lists or sections");
            const std::string key = it->first.Scalar();
            const std::string sub = path.empty() ? key : path + "." + key;
            d.map.push_back(MapEntry{key, km, convert(ctx, it->second, origin, sub)});
        }
        break;
    }
    return d;
}

std::string trim(const std::string& s) {
    std::size_t a = 0, b = s.size();
    while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
    return s.substr(a, b - a);
}

//! One step of an override path: a key, or a list index.
struct Step {
    bool is_index{false};
    std::string key;
    std::size_t index{0};
};

std::vector<Step> parsePath(const Context& ctx, const Mark& m, const std::string& path) {
    const std::string usage =
        "an override is key.path=value, e.g. sph.dx=0.01 or bodies[0].velocity=[1,0,0]";
    std::vector<Step> steps;
    std::size_t i = 0;
    const std::size_t n = path.size();
    if (n == 0) ctx.fail(m, "", "empty key path; " + usage);
    while (i < n) {
        std::size_t j = i;
        while (j < n && path[j] != '.' && path[j] != '[') ++j;
        if (j == i) ctx.fail(m, path, "empty key name in '" + path + "'; " + usage);
        steps.push_back(Step{false, path.substr(i, j - i), 0});
        i = j;
        while (i < n && path[i] == '[') {
            std::size_t close = path.find(']', i);
            if (close == std::string::npos) ctx.fail(m, path, "missing ']' in '" + path + "'");
            const std::string digits = path.substr(i + 1, close - i - 1);
            if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
                ctx.fail(m, path, "list index '" + digits + "' in '" + path + "' is not a number >= 0");
            steps.push_back(Step{true, {}, static_cast<std::size_t>(std::stoul(digits))});
            i = close + 1;
        }
        if (i < n) {
            if (path[i] != '.')
                ctx.fail(m, path, "unexpected '" + std::string(1, path[i]) + "' in '" + path + "'; " + usage);
            ++i;
            if (i == n) ctx.fail(m, path, "key path '" + path + "' ends with '.'");
        }
    }
    return steps;
}

} // namespace

DNode parseYaml(const Context& ctx, const std::string& text, int origin) {
    std::vector<YAML::Node> docs;
    try {
        docs = YAML::LoadAll(text);
    } catch (const YAML::Exception& e) {
        ctx.fail(markOf(e.mark, origin), "", "YAML syntax error: " + e.msg);
    }
    if (docs.size() > 1)
        ctx.fail(Mark{0, 0, origin}, "",
                 "the text holds " + std::to_string(docs.size()) +
                     " YAML documents (separated by '---'); a deck is one document");
    if (docs.empty()) return DNode{};
    return convert(ctx, docs.front(), origin, "");
}

void applyOverride(const Context& ctx, DNode& root, int index) {
    const std::string& text = ctx.overrides.at(static_cast<std::size_t>(index));
    const Mark m{0, 0, index};
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos)
        ctx.fail(m, "", "expected key.path=value, e.g. sph.dx=0.01 (no '=' found)");
    const std::string path = trim(text.substr(0, eq));
    const std::vector<Step> steps = parsePath(ctx, m, path);
    DNode value = parseYaml(ctx, text.substr(eq + 1), index);
    value.mark = m;

    DNode* cur = &root;
    MapEntry* last_entry = nullptr;
    std::string walked;
    for (std::size_t s = 0; s < steps.size(); ++s) {
        const Step& st = steps[s];
        if (!st.is_index) {
            if (cur->type == DNode::Type::Null) {
                cur->type = DNode::Type::Map;
                cur->mark = m;
            }
            if (cur->type != DNode::Type::Map)
                ctx.fail(m, path,
                         "cannot set '" + path + "': '" + walked + "' is a " +
                             (cur->type == DNode::Type::Seq ? "list" : "value") + ", not a section");
            MapEntry* found = nullptr;
            for (auto& e : cur->map)
                if (e.key == st.key) {
                    found = &e;
                    break;
                }
            if (!found) {
                cur->map.push_back(MapEntry{st.key, m, DNode{}});
                found = &cur->map.back();
                found->value.mark = m;
            }
            last_entry = (s + 1 == steps.size()) ? found : nullptr;
            cur = &found->value;
            walked = walked.empty() ? st.key : walked + "." + st.key;
        } else {
            if (cur->type != DNode::Type::Seq)
                ctx.fail(m, path, "cannot set '" + path + "': '" + walked + "' is not a list");
            if (st.index >= cur->seq.size())
                ctx.fail(m, path,
                         "cannot set '" + path + "': index " + std::to_string(st.index) +
                             " is out of range ('" + walked + "' has " +
                             std::to_string(cur->seq.size()) + " entries)");
            last_entry = nullptr;
            cur = &cur->seq[st.index];
            walked += "[" + std::to_string(st.index) + "]";
        }
    }
    *cur = std::move(value);
    if (last_entry) last_entry->key_mark = m;
}

} // namespace deck
} // namespace amalgam
