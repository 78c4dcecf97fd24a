// Writes new parameter values into a model file's own text (the fitted model of `ttfit fit`,
// docs/calibration_format.md "The fitted model file"). Each value is spliced in at the place the
// loader recorded for it (ParameterInfo::location), in the unit written there, with the shortest
// digits that round-trip; the rest of the text (comments, layout, quoting, line endings, every
// other value) stays byte for byte as it was. The YAML tree is only read, never modified or
// re-emitted.
#pragma once

#include <string>
#include <vector>

namespace ttfit::models {

// `text` is a model file, `source_name` names it in messages, `values_si` is the full parameter
// vector (SI, ParameterSet order) of the model that `text` loads into. Every value that differs
// from the text's own is written, by the form of its location:
//   scalar, list item, {values, unit} item: the number of that scalar is replaced, its unit (and
//       quotes, if any) kept; a {values, unit} item is written in the map's unit;
//   string table "[0, 1000] rpm": the item's number inside the string is replaced;
//   default (the key is absent from the file): `key: <value> <SI unit>` is inserted into the map
//       that would hold it: a flow map gets it before its closing brace, a block map a line before
//       its first key at that key's indentation; anything else is refused (runtime_error);
//   derived (computed by the element from other values): std::runtime_error naming the
//       parameter: the file has no place for it.
//   inherited (a variant's value written in its base file): `path: value unit` (the unit the
//       base wrote it in, SI when that was written apart from the number; the path quoted unless
//       plain) is inserted into the variant's `set:` map, which is appended at the end when the
//       variant has none; the base file is never written.
// `header` (comment lines without line endings, '#' added where missing) goes on top, after a
// byte-order mark. `written_to` (optional) is where the result will be stored: a variant's
// `base:` is rewritten to the same base file as seen from there. The result is reloaded with
// LoadModelFromString (as if stored at `written_to`, when given) and every parameter that is not
// derived must equal values_si to 1e-12 relative, else std::runtime_error naming the parameter
// (a derived one is recomputed by its element from the written values).
std::string WriteParameterValues(const std::string& text, const std::string& source_name,
                                 const std::vector<double>& values_si, const std::string& header = "",
                                 const std::string& written_to = "");

// A variant (docs/model_format.md "Variants") as one whole model text: its base's text (itself
// flattened when a variant) with the variant's pins in `pinned:`, the variant's `model` and
// `description`, and every value the variant holds written in (WriteParameterValues). A model
// that is no variant comes back unchanged. For what must patch a model's text (diagnosis adds
// elements). std::runtime_error when the base cannot be read, or its `pinned:`, `model:` or
// `description:` spans lines.
std::string FlattenModelText(const std::string& text, const std::string& source_name);

// The shortest decimal text that reads back as exactly `v` ("17", "0.30095", "1e-05").
std::string RoundTripNumber(double v);

}  // namespace ttfit::models
