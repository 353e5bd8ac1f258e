// Warnings and notes on stderr. Every warning is also recorded so that tests (and the render
// summary) can see what was said; `--quiet` silences notes but never warnings.
#pragma once

#include <string>
#include <vector>

namespace relief {

void log_warning(const std::string& message);  // a repeat of an earlier warning (until cleared) is dropped
void log_note(const std::string& message);  // progress-like information; silenced by set_quiet
void set_quiet(bool quiet);
bool is_quiet();
std::vector<std::string> recorded_warnings();
void clear_recorded_warnings();

}  // namespace relief
