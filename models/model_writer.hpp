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
// `header` (comment lines without line endings, '#' added where missing) goes on top, after a
// byte-order mark. The result is reloaded with LoadModelFromString and every parameter that is
// not derived must equal values_si to 1e-12 relative, else std::runtime_error naming the
// parameter (a derived one is recomputed by its element from the written values).
std::string WriteParameterValues(const std::string& text, const std::string& source_name,
                                 const std::vector<double>& values_si, const std::string& header = "");

// The shortest decimal text that reads back as exactly `v` ("17", "0.30095", "1e-05").
std::string RoundTripNumber(double v);

}  // namespace ttfit::models
