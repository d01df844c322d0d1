// SPDX-License-Identifier: Apache-2.0
// The state worth keeping across restarts (DESIGN.md §5): the last good alignment and the book
// of the run in progress.
// Written atomically (temp file + fsync + rename + fsync of the directory), so a crash
// or power loss leaves either the old file or the new one, never a torn one.
#pragma once

#include <cstdint>
#include <string>

namespace bimprojd {

struct SavedAlignment {
  std::string site_id;   ///< site map the alignment was made against
  double T_bim_map[16];  ///< row-major, rigid
  double score = 0;      ///< alignment score S when it was found
  int64_t utime = 0;     ///< message time it was found [us]
};

class StateStore {
 public:
  explicit StateStore(std::string dir) : dir_(std::move(dir)) {}
  std::string path() const { return dir_ + "/alignment.state"; }
  std::string run_path() const { return dir_ + "/run.state"; }

  /// Saves atomically; false with a message on any I/O failure (the old file is kept).
  bool save(const SavedAlignment& a, std::string* error) const;
  /// Loads and validates (finite, rigid, non-empty site id). Returns 1 loaded, 0 no
  /// file, -1 present but unusable (message in `error`; the file is left for inspection).
  int load(SavedAlignment* out, std::string* error) const;

  /// The run book (RunBook::serialize), saved atomically like the alignment.
  bool save_run(const std::string& text, std::string* error) const;
  /// 1 read into `text`, 0 no file, -1 unreadable (message in `error`).
  int load_run(std::string* text, std::string* error) const;
  /// Removes the run book (the run has ended); false with a message if it stays.
  bool remove_run(std::string* error) const;

 private:
  bool write_atomically(const std::string& path, const std::string& text, std::string* error) const;
  std::string dir_;
};

}  // namespace bimprojd
