// Writing a file so that it appears whole or not at all: `write` fills a temporary file beside the
// target (same folder, hence the same file system, same extension so format-sniffing writers pick
// the right format), which is then renamed into place. On any failure the temporary is removed and
// the target is left as it was.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace relief {

// `write(temporary_path)` throws on failure; a failed rename throws std::filesystem::filesystem_error.
// The rename would replace a device or FIFO with a plain file: as root, `--json /dev/full` made
// /dev/full a JSON file. Checked here, and by check_output_path before any work.
inline void require_replaceable(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path + ": is not a regular file (a device, FIFO or socket): outputs are written to files");
}

template <typename Write> void write_atomically(const std::string& path, Write write) {
  namespace fs = std::filesystem;
  fs::path target(path);
  require_replaceable(path);
  fs::path temporary = target.parent_path() / ("." + target.stem().string() + ".tmp" + std::to_string(getpid()) +
                                               target.extension().string());
  try {
    write(temporary.string());
    fs::rename(temporary, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

inline void write_text_file(const std::string& path, const std::string& text) {
  write_atomically(path, [&](const std::string& temporary) {
    std::ofstream file(temporary);
    file << text;
    file.close();  // the buffer's last bytes go out here: a full disk shows only now
    if (!file) throw std::runtime_error(path + ": write failed (is the disk full?)");
  });
}

}  // namespace relief
