// The report of a variants campaign's database (docs/variants.md): what each variant decided, the
// candidate designs scored under every variant (regret heat map and table), the robust choice,
// and where each variant's own report comes from. One JSON document; report/variants.js draws it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "engine/common/expected.h"

namespace vida::report {

// {"kind": "variants", "name", "database", "folder", "config_text", "variants": [...],
//  "candidates": [{"gap_m", "cor", "chosen_by", "worst_regret", "robust", "cells": [{variant,
//  score, rank, regret, score_kind}]}], "robust": {...} | null}.
Expected<nlohmann::json> BuildVariantsReport(const std::string& db_path);

// The self-contained page (plotly.js and the renderer inlined).
std::string RenderVariantsHtml(const nlohmann::json& data);

}  // namespace vida::report
