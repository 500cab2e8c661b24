#include "cli/output.hpp"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <vector>

#include "hulltrack/error.hpp"

namespace hulltrack::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kListName = ".hulltrack-outputs";

// Absolute and normal, without a trailing separator ("out/" is "out").
fs::path normalTarget(const std::string& text) {
  fs::path p = fs::absolute(fs::path(text)).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

[[noreturn]] void refuse(const std::string& flag, const std::string& target,
                         const std::string& why) {
  throw Error(flag + " " + target + ": " + why);
}

// A hidden name beside `target`, unique to this process.
fs::path beside(const fs::path& target, const std::string& what) {
  std::string name = ".";
  name += target.filename().string();
  name += ".hulltrack-";
  name += what;
  name += "-";
  name += std::to_string(getpid());
  return target.parent_path() / name;
}

// Every entry under `dir`, relative, '/'-separated, directories ending in '/', sorted.
std::vector<std::string> listTree(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    std::string rel = fs::relative(e.path(), dir).generic_string();
    if (e.is_directory() && !e.is_symlink()) rel += "/";
    out.push_back(rel);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The first entry of `dir` that its .hulltrack-outputs does not list, "" when there is none;
// the list itself missing or unreadable: its name. A directory it does not list that is
// another command's output directory, all of it hulltrack's by its own list (eval beside a
// run's joints), is hulltrack's too.
std::string firstForeignEntry(const fs::path& dir) {
  std::ifstream in(dir / kListName);
  nlohmann::json list = nlohmann::json::parse(in, nullptr, false);
  if (!list.is_object() || !list.contains("files") || !list["files"].is_array())
    return std::string(kListName) + " (the list of what hulltrack wrote there) is missing";
  std::set<std::string> ours;
  for (const auto& f : list["files"])
    if (f.is_string()) ours.insert(f.get<std::string>());
  std::string owned;  // the last unlisted directory found to be hulltrack's, "" for none
  for (const std::string& rel : listTree(dir)) {
    if (rel == kListName || ours.count(rel)) continue;
    if (!owned.empty() && rel.compare(0, owned.size(), owned) == 0) continue;
    if (rel.back() == '/' && fs::exists(dir / rel / kListName) &&
        firstForeignEntry(dir / rel).empty()) {
      owned = rel;
      continue;
    }
    return "'" + rel + "'";
  }
  return "";
}

// What a non-empty directory holds, for the message: up to three names and the count.
std::string describeContents(const fs::path& dir) {
  std::vector<std::string> names;
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (names.size() < 3) names.push_back(e.path().filename().string());
    ++n;
  }
  std::sort(names.begin(), names.end());
  std::string text;
  for (const std::string& s : names) text += (text.empty() ? "" : ", ") + s;
  if (n > names.size()) text += ", ...";
  return std::to_string(n) + (n == 1 ? " entry: " : " entries: ") + text;
}

// Refuses `target` unless it may take a command's outputs (see OutputDir).
void checkDirTarget(const fs::path& target, const std::string& written, bool force,
                    const std::string& flag) {
  std::error_code ec;
  const fs::file_status st = fs::status(target, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(st)) refuse(flag, written, "is a file, not a directory");
  if (fs::is_empty(target, ec)) return;
  if (!force)
    refuse(flag, written,
           "is not empty (" + describeContents(target) +
               "): give a new directory, or --force "
               "to replace the outputs hulltrack wrote there");
  const std::string foreign = firstForeignEntry(target);
  if (!foreign.empty())
    refuse(flag, written,
           "holds " + foreign +
               ", which hulltrack did not write there: --force replaces only hulltrack's own "
               "outputs; give a new directory");
}

}  // namespace

OutputDir::OutputDir(const std::string& target, bool force, const std::string& command,
                     const std::string& flag)
    : written_(target), command_(command), flag_(flag) {
  if (target.empty()) throw Error(flag + ": no directory given");
  target_ = normalTarget(target);
  checkDirTarget(target_, written_, force, flag_);
  std::error_code ec;
  fs::create_directories(target_.parent_path(), ec);
  if (ec) refuse(flag_, written_, "its directory cannot be created: " + ec.message());
  staging_ = beside(target_, "partial");
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec)
    refuse(flag_, written_, "cannot be written: " + ec.message());
  force_ = force;
}

OutputDir::~OutputDir() {
  if (committed_ || keep_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void OutputDir::commit() {
  if (committed_) return;
  nlohmann::json list;
  list["hulltrack_outputs"] = 1;
  list["command"] = command_;
  list["files"] = listTree(staging_);
  {
    std::ofstream out(staging_ / kListName);
    out << list.dump(1) << "\n";
    if (!out) refuse(flag_, written_, "cannot be written");
  }
  // The target may have changed while the command ran: checked again, and the new
  // outputs kept where they are when it may no longer take them.
  try {
    checkDirTarget(target_, written_, force_, flag_);
  } catch (const Error& e) {
    keep_ = true;
    throw Error(std::string(e.what()) + " (it changed during the run; the new outputs are in " +
                staging_.string() + ")");
  }
  std::error_code ec;
  if (fs::exists(target_)) {
    const fs::path old = beside(target_, "old");
    fs::remove_all(old, ec);
    fs::rename(target_, old, ec);
    if (ec) refuse(flag_, written_, "the old outputs cannot be moved aside: " + ec.message());
    fs::rename(staging_, target_, ec);
    if (ec) {
      std::error_code back;
      fs::rename(old, target_, back);
      refuse(flag_, written_, "cannot be replaced: " + ec.message());
    }
    fs::remove_all(old, ec);
  } else {
    fs::rename(staging_, target_, ec);
    if (ec) refuse(flag_, written_, "cannot be created: " + ec.message());
  }
  committed_ = true;
}

OutputFile::OutputFile(const std::string& target, const std::string& flag)
    : written_(target), flag_(flag) {
  if (target.empty()) throw Error(flag + ": no file given");
  target_ = normalTarget(target);
  std::error_code ec;
  if (fs::is_directory(target_, ec)) refuse(flag_, written_, "is a directory, not a file");
  fs::create_directories(target_.parent_path(), ec);
  if (ec) refuse(flag_, written_, "its directory cannot be created: " + ec.message());
  staging_ = beside(target_, "partial");
  if (!std::ofstream(staging_)) refuse(flag_, written_, "cannot be written");
}

OutputFile::~OutputFile() {
  if (committed_) return;
  std::error_code ec;
  fs::remove(staging_, ec);
}

void OutputFile::commit() {
  std::error_code ec;
  fs::rename(staging_, target_, ec);
  if (ec) refuse(flag_, written_, "cannot be written: " + ec.message());
  committed_ = true;
}

void checkOutputFile(const std::string& target, const std::string& flag) {
  const OutputFile probe(target, flag);  // created and removed again
}

}  // namespace hulltrack::cli
