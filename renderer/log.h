// Warnings and notes on stderr. Every warning is also recorded so that tests (and the render
// summary) can see what was said; `--quiet` silences notes but never warnings.
#pragma once

#include <string>
#include <vector>

namespace relief {

// A repeat of an earlier warning (until cleared) is dropped; so is one whose `repeat_key` was given
// before (a scene value read once per animation frame warns once, at the first frame).
void log_warning(const std::string& message, const std::string& repeat_key = {});
void log_note(const std::string& message);  // progress-like information; silenced by set_quiet
void set_quiet(bool quiet);
bool is_quiet();
std::vector<std::string> recorded_warnings();
void clear_recorded_warnings();
// Text for the terminal: bytes that are not UTF-8, and control characters, become \xNN (messages quote
// files, and a parse error's "last read" quotes a garbage file's raw bytes). Warnings, notes and
// main's errors all pass through it. Newlines are kept unless `keep_newlines` is false (one-line
// fields, such as an OBJ's object names).
std::string printable_utf8(const std::string& text, bool keep_newlines = true);

}  // namespace relief
