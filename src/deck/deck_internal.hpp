// SPDX-License-Identifier: BSD-3-Clause
//! \file deck_internal.hpp
//! \brief Internals of the deck reader: a small YAML tree that remembers where each value came
//! from (file position or command-line override), the key schema, and error helpers.
//! \cond Impl
#pragma once

#include <amalgam/deck/deck.hpp>

#include <string>
#include <vector>

namespace amalgam::deck {

//! Where a value or key came from. `origin` < 0: the deck file (line/column 1-based, 0 if
//! unknown); otherwise the index of the override in `Context::overrides`.
struct Mark {
    int line{0};
    int column{0};
    int origin{-1};
};

struct MapEntry;

//! A YAML value, converted from yaml-cpp so that overrides can be spliced in with their own origin
//! and duplicate keys stay visible.
struct DNode {
    enum class Type { Null, Scalar, Seq, Map };
    Type type{Type::Null};
    Mark mark;
    std::string scalar;          //!< Scalar: its text
    bool quoted{false};          //!< Scalar: written quoted (or tagged !!str), so never a number
    std::vector<DNode> seq;      //!< Seq: items
    std::vector<MapEntry> map;   //!< Map: entries in document order (duplicates kept)
};

struct MapEntry {
    std::string key;
    Mark key_mark;
    DNode value;
};

//! One load: the file name and the overrides, so errors can say where a value came from.
struct Context {
    std::string file;
    std::vector<std::string> overrides;

    [[noreturn]] void fail(const Mark& where, const std::string& key_path,
                           const std::string& message) const;
};

//! Parse YAML text into a DNode tree (file origin). Throws DeckError on syntax errors, on more
//! than one document and on non-scalar keys.
DNode parseYaml(const Context& ctx, const std::string& text, int origin);

//! Apply override number `index` of `ctx.overrides` (`key.path=value`) to `root`.
void applyOverride(const Context& ctx, DNode& root, int index);

// ---------------------------------------------------------------- schema

//! The keys allowed in one section, identified by its pattern.
struct SectionSchema {
    const char* pattern;             //!< "" is the top level
    std::vector<std::string> keys;   //!< in the order the resolved deck writes them
};

//! All sections of the schema.
const std::vector<SectionSchema>& schema();
//! The section with this pattern; throws std::logic_error if there is none.
const SectionSchema& sectionSchema(const std::string& pattern);

//! Edit distance (optimal string alignment: insertions, deletions, substitutions and
//! transpositions of neighbours each cost 1).
std::size_t editDistance(const std::string& a, const std::string& b);
//! The candidate nearest to `word` if it is near enough to be a likely typo, else "".
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);

// ---------------------------------------------------------------- output

//! A number written with the fewest digits that read back to the same `real`.
std::string formatReal(real v);

} // namespace amalgam::deck
//! \endcond
