// The report's embedded assets (assets.cpp): its script and style sheet.
#pragma once

#include <string_view>

namespace ttfit::report {

std::string_view ReportJs();
std::string_view ReportCss();

}  // namespace ttfit::report
