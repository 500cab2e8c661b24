#pragma once
// Outputs of the commands, checked up front and written so that old and new results never
// mix (README "Outputs").
//
// OutputDir: a command's output directory (run, hull, silhouettes, synth, eval). Before any
// work it refuses a target that is a file, or a non-empty directory unless --force; with
// --force it refuses one holding anything hulltrack did not write there (what the
// .hulltrack-outputs list of the last command does not name). Everything is written into a
// fresh staging directory beside the target (".NAME.hulltrack-partial-PID"); commit() lists
// what was written in .hulltrack-outputs and renames the staging directory into place,
// after moving the old outputs (--force) aside and before deleting them. Without commit()
// (the command failed) the staging directory is removed and the target is left as it was.
//
// OutputFile: one output file (bench --json): the target must not be a directory, and a
// staging file beside it is created up front (so that a path that cannot be written is
// refused before the work); commit() renames it into place.
//
// Errors are hulltrack::Error naming the flag and the path as the user wrote them.
#include <filesystem>
#include <string>

namespace hulltrack::cli {

class OutputDir {
 public:
  // `command` is recorded in .hulltrack-outputs; `flag` names the option in errors.
  OutputDir(const std::string& target, bool force, const std::string& command,
            const std::string& flag = "--out");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  // Where to write: the staging directory until commit(), the target after it.
  const std::filesystem::path& dir() const { return committed_ ? target_ : staging_; }
  // The target as the user wrote it, for messages.
  const std::string& name() const { return written_; }
  // Lists the staging directory's contents and moves it into place.
  void commit();

 private:
  std::string written_, command_, flag_;
  std::filesystem::path target_, staging_;
  bool force_ = false;
  bool committed_ = false;
  bool keep_ = false;  // the staging directory outlives this (the target changed meanwhile)
};

class OutputFile {
 public:
  OutputFile(const std::string& target, const std::string& flag);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // The staging file to write.
  const std::filesystem::path& path() const { return staging_; }
  void commit();

 private:
  std::string written_, flag_;
  std::filesystem::path target_, staging_;
  bool committed_ = false;
};

// An output file that a library function writes by its name (calibration and rig files,
// whose format follows the name): refuses, before the work, a path that is a directory or
// whose directory cannot be created or written (a probe file is created there and removed).
void checkOutputFile(const std::string& target, const std::string& flag);

}  // namespace hulltrack::cli
