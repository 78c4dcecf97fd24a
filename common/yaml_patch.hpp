// Edits of a YAML file's own text that keep everything else byte for byte (comments, layout,
// quoting, line ends): replace one value, insert a map entry, add or replace a sequence item.
// Used where ttfit writes a changed copy of a user's file (an augmented model, a CALIB that
// points at it: `ttfit diagnose --apply`), so the user recognises their file in the result.
//
// A node is named by its key path from the document's root map: {"elements", "damper_fric",
// "torque"}; inside a sequence a path element is the item's index ("parameters", "2"). The
// text is parsed with yaml-cpp only to find where nodes start (their marks); where a node ends
// is found in the text: a flow collection at its matching bracket, a quoted scalar at its
// closing quote, a plain scalar at the end of its line (or, inside a flow collection, at the
// next ',' ']' '}'), a block collection at the line of the next key or item after it.
// New values are written as given (the caller passes flow-style YAML: "{type: damper, ...}").
//
// Every function returns the edited text and throws std::runtime_error naming `source` and the
// path when the path does not exist or the edit is not possible (e.g. an alias or a tag where the
// value is), and std::invalid_argument when the text is not YAML. None checks the meaning of the
// result: the caller reloads it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace ttfit::yaml_patch {

using KeyPath = std::vector<std::string>;

// True when the node at `path` exists.
bool Has(const std::string& text, const KeyPath& path);

// Replaces the value at `path` (a scalar or a whole collection) with `value`.
std::string ReplaceValue(const std::string& text, const std::string& source, const KeyPath& path,
                         const std::string& value);

// Inserts `key: value` into the map at `map_path` (which must not hold `key`): into a flow map
// after its '{'; into a block map before its first key, at that key's indentation, as one line
// ending in "  # comment" when `comment` is not empty. An empty `map_path` is the root map.
std::string InsertMapEntry(const std::string& text, const std::string& source, const KeyPath& map_path,
                           const std::string& key, const std::string& value, const std::string& comment = "");

// Adds `item` to the sequence at `seq_path`: a flow sequence gets it before its ']', a block
// sequence as a new "- item" line after its last item. When `seq_path` names a key of the root
// map that does not exist, "key:\n  - item\n" is appended to the text.
std::string AppendSequenceItem(const std::string& text, const std::string& source, const KeyPath& seq_path,
                               const std::string& item, const std::string& comment = "");

// Removes item `index` of the sequence at `seq_path` (its whole lines in a block sequence; the
// item and its comma in a flow sequence).
std::string RemoveSequenceItem(const std::string& text, const std::string& source, const KeyPath& seq_path,
                               std::size_t index);

// Removes the map entry `key` of the map at `map_path` (its whole lines in a block map; the entry
// and its comma in a flow map).
std::string RemoveMapEntry(const std::string& text, const std::string& source, const KeyPath& map_path,
                           const std::string& key);

}  // namespace ttfit::yaml_patch
