// SPDX-License-Identifier: BSD-3-Clause
//! \file deck.hpp
//! \brief The input deck: strict YAML reader, command-line overrides, resolved-deck writer.
//!
//! A deck is YAML text (see `inputs/reference.yaml`, which documents every key). Loading it
//! parses the text, applies `--set key.path=value` overrides, checks every key and value
//! (unknown or misspelt keys, types, ranges, enumerations, cross-key conflicts), fills in the
//! defaults of `Config` and returns the result. Every problem is reported as a `DeckError`
//! that names the file, line, column and dotted key path, before any particle is made.
//!
//! Host-only; does not touch MPI (the app reads the file on rank 0 and broadcasts the text).
#pragma once

#include <amalgam/deck/config.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace amalgam {

//! A problem with a deck. `what()` is one readable line such as
//! `deck.yaml:12:5: error: unknown key 'kernal' in section 'sph' (did you mean 'kernel'?)`
//! or, for a problem that came from an override,
//! `command line --set 'sph.kernal=cubic_spline': error: unknown key 'kernal' ...`.
struct DeckError : std::runtime_error {
    DeckError(std::string file, int line, int column, std::string key_path, std::string message,
              std::string override_text = {});

    std::string file;          //!< deck file name as given to the loader
    int line{0};               //!< 1-based line; 0 when unknown or when the value came from an override
    int column{0};             //!< 1-based column; 0 when unknown or from an override
    std::string key_path;      //!< dotted key path, e.g. `sph.kernel`, `bodies[1].shape.box.lower`
    std::string message;       //!< the message without the location prefix
    std::string override_text; //!< the `key.path=value` override that caused it; empty if from the file
};

//! Parse `yaml_text`, apply `overrides` (each `key.path=value`, the value parsed as YAML; list
//! elements as `bodies[0].velocity=[1,0,0]`; later overrides win; an override replaces the whole
//! value at its path), validate, fill defaults. Sets `deck_path = file_name` and `resolved_yaml`.
//! Throws DeckError.
Config loadDeckFromString(const std::string& yaml_text, const std::string& file_name,
                          const std::vector<std::string>& overrides = {});

//! Read the file at `path`, then `loadDeckFromString(text, path, overrides)`. Throws DeckError
//! (also when the file cannot be read).
Config loadDeckFile(const std::string& path, const std::vector<std::string>& overrides = {});

//! The fully resolved deck (every key, defaults included) as YAML that `loadDeckFromString`
//! accepts and that loads back to the same Config (numbers are written so they round-trip).
std::string resolvedYaml(const Config& config);

//! Every key path the reader knows, in pattern form: sections and leaves, e.g. `sph`,
//! `sph.kernel`, `materials.<name>.sound_speed`, `bodies[].shape.box.lower`. Nested shapes
//! (inside union / difference) use the same `bodies[].shape.` keys.
const std::vector<std::string>& deckKeyPaths();

} // namespace amalgam
