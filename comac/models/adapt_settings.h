// The settings an adaptation method runs with, from a source checkpoint: the preset's "adapt"
// object (the current built-in preset's when the checkpoint was trained with one), "key=value"
// overrides over it, and one method's section. Shared by the command-line tool and the C API.
#pragma once
#include <string>

#include "comac/models/source_model.h"
#include "comac/util/json.h"

namespace comac::models {

// "a.b=1,c.d=true": each value parsed as JSON when it parses, else taken as a string. `what`
// names the source of the spec in errors ("--set").
void apply_overrides(json::Value& root, const std::string& spec, const std::string& what = "--set");
// `text` over `root`: a JSON object (first non-blank character '{') merged key by key into it
// (nested objects merged, other values replaced), else "key=value,..." as apply_overrides.
void apply_settings(json::Value& root, const std::string& text, const std::string& what);
// Loads a source checkpoint for adaptation. The adaptation settings come from the current
// built-in preset of the same name when there is one (so improved defaults reach old
// checkpoints), else from the checkpoint's own preset.
SourceModel load_source_for_adapt(const std::string& path);
// The preset's settings for `method` (null, the method's defaults, when it has none).
json::Value method_adapt_settings(const Preset& preset, const std::string& method);

}  // namespace comac::models
