#include "fitter/tools/video_run.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/record_file.h"
#include "fitter/algorithms.h"
#include "fitter/tools/fit_output.h"

namespace aam25d {

namespace fs = std::filesystem;
using Json = nlohmann::json;

VideoRunFiles::VideoRunFiles(const std::string& out_dir, const std::string& stem) {
  const fs::path out(out_dir);
  json = (out / (stem + ".json")).string();
  log_name = stem + ".frames.jsonl";
  log = (out / log_name).string();
  pts_dir = (out / (stem + "_pts")).string();
  overlay = (out / (stem + "_overlay.mp4")).string();
}

FrameLog::FrameLog(const std::string& path, std::uintmax_t keep_bytes) : path_(path) {
  std::error_code ec;
  if (keep_bytes == 0) {
    fs::remove(path, ec);
  } else {
    fs::resize_file(path, keep_bytes, ec);  // drops a torn last line
    if (ec) throw Error(path, "cannot cut the frame log to its complete lines: " + ec.message());
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(path, std::string("cannot open the frame log: ") + std::strerror(errno));
  last_sync_ = std::chrono::steady_clock::now();
}

FrameLog::~FrameLog() {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
  }
}

void FrameLog::append(const Json& record) {
  const std::string line = record.dump() + "\n";  // dump() writes no newline of its own
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw Error(path_, std::string("cannot write the frame log: ") + std::strerror(errno));
    done += static_cast<size_t>(n);
  }
  if (std::chrono::steady_clock::now() - last_sync_ >= std::chrono::seconds(1)) sync();
}

void FrameLog::sync() {
  if (::fdatasync(fd_) != 0)
    throw Error(path_, std::string("cannot flush the frame log to disk: ") + std::strerror(errno));
  last_sync_ = std::chrono::steady_clock::now();
}

FrameLogContents readFrameLog(const std::string& path,
                              const std::function<void(const Json&)>& each) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open the frame log");
  FrameLogContents c;
  std::string line, pending_error;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const bool complete = !in.eof();  // getline stopped at a newline
    Json record;
    try {
      record = Json::parse(line);
    } catch (const Json::parse_error& e) {
      pending_error = e.what();
    }
    if (!pending_error.empty() || !complete) {
      // Torn if nothing follows; corrupt otherwise.
      if (in.peek() != std::char_traits<char>::eof())
        throw Error(path, "line " + std::to_string(line_number) + " is not a JSON record (" +
                              pending_error + "): the frame log is corrupt");
      c.torn = true;
      break;
    }
    const int frame = record.value("frame", -1);
    if (frame != c.frames)
      throw Error(path, "line " + std::to_string(line_number) + " holds frame " +
                            std::to_string(frame) + " where frame " + std::to_string(c.frames) +
                            " was due: the frame log is corrupt");
    each(record);
    ++c.frames;
    c.good_bytes += line.size() + 1;
  }
  if (in.bad()) throw Error(path, "cannot read the frame log");
  return c;
}

void writeFinishedVideoJson(const std::string& path, const Json& header, const Json& summary,
                            const std::string& log, int frames) {
  writeFileAtomically(path, [&](std::ostream& out) {
    std::ifstream in(log, std::ios::binary);
    if (!in) throw Error(log, "cannot open the frame log");
    Json head = header;
    head["summary"] = summary;
    // The header's fields indented as every other JSON of the tool, then the frames, one per
    // line as the log holds them.
    std::string text = head.dump(2);
    text.pop_back();  // the closing brace
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    out << text << ",\n  \"frames\": [";
    std::string line;
    for (int f = 0; f < frames; ++f) {
      if (!std::getline(in, line)) throw Error(log, "ended before frame " + std::to_string(f));
      out << (f ? ",\n    " : "\n    ") << line;
    }
    out << (frames ? "\n  ]\n}\n" : "]\n}\n");
  });
}

Json readVideoJsonHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open the file");
  // Discarding the top-level key "frames" discards its value as it is parsed.
  const Json::parser_callback_t skip_frames = [](int depth, Json::parse_event_t event,
                                                 Json& parsed) {
    return !(depth == 1 && event == Json::parse_event_t::key && parsed == "frames");
  };
  try {
    return Json::parse(in, skip_frames);
  } catch (const Json::exception& e) {
    throw Error(path, std::string("is not valid JSON (") + e.what() + ")");
  }
}

std::optional<std::string> runMismatch(const Json& stored, const Json& current) {
  for (const auto& [key, value] : current.items()) {
    const Json was = stored.contains(key) ? stored.at(key) : Json();
    if (was != value)
      return key + ": " + (was.is_null() ? "none" : was.dump()) + " (this run: " + value.dump() +
             ")";
  }
  for (const auto& [key, value] : stored.items())
    if (!current.contains(key)) return key + ": " + value.dump() + " (this run: none)";
  return std::nullopt;
}

Json runIdentityOf(const std::string& model_path, const Params& p, const StartOptions& start,
                   const std::optional<int>& frames_limit) {
  char checksum[16];
  std::snprintf(checksum, sizeof checksum, "%08x", recordFileChecksum(model_path));
  std::error_code ec;
  std::string robust = "mad";
  if (p.robust_scale == RobustScale::kFraction) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "fraction:%.17g", p.outlier_fraction);
    robust = buf;
  }
  return {{"model_checksum", checksum},
          {"model_bytes", fs::file_size(model_path, ec)},
          {"algorithm", algorithmName(p.algorithm)},
          {"max_iterations", p.max_iterations},
          {"stall_iterations", p.stall_iterations},
          {"levels", p.coarse_to_fine ? "all" : "finest"},
          {"prior", p.prior_weight ? Json(*p.prior_weight) : Json("model")},
          {"pixel_noise", pixelNoiseName(p.pixel_noise)},
          {"robust_scale", robust},
          {"init", initKindName(start.init)},
          {"detector", start.detector},
          {"anchors", start.anchor_sd ? Json(*start.anchor_sd) : Json("model")},
          {"start_shape", start.shape_sd},
          {"threads", p.threads},
          {"frames_limit", frames_limit ? Json(*frames_limit) : Json()}};
}

RunState storedRunState(const VideoRunFiles& files, const std::string& video,
                        const std::string& out_dir, const Json& identity) {
  std::error_code ec;
  if (!fs::exists(files.json, ec))
    throw Error(video, "--resume: '" + out_dir + "' holds no run of this video (no " +
                           fs::path(files.json).filename().string() +
                           "); run without --resume to start one");
  Json stored = readVideoJsonHeader(files.json);
  if (!stored.is_object() || !stored.contains("run"))
    throw Error(files.json, "--resume: not a video run of this version of aam25d-fit (no \"run\")");
  if (const std::optional<std::string> m = runMismatch(stored["run"], identity))
    throw Error(files.json, "--resume: a run of another model, video or options; " + *m);
  if (!stored.contains("partial")) return {RunState::kComplete, std::move(stored)};
  const int frames = stored["partial"].value("frames", 0);
  if (frames > 0 && !fs::exists(files.log, ec))
    throw Error(files.log, "--resume: missing, but " + files.json + " says " +
                               std::to_string(frames) + " frames were finished");
  return {RunState::kPartial, std::move(stored)};
}

namespace {

// Temporaries that a killed run left in `dir`: files whose names start with `prefix` (an
// unfinished overlay, a landmark file being written: common/atomic_file.h names them
// ".NAME.tmp-...").
void removeTemporaries(const std::string& dir, const std::string& prefix) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir.empty() ? "." : dir, ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) fs::remove(e.path(), ec);
}

}  // namespace

VideoRun::VideoRun(VideoRunFiles files, Json header, const RunState& state,
                   const std::string& video)
    : files_(std::move(files)), header_(std::move(header)), state_(state), video_(video) {
  const std::string out = fs::path(files_.json).parent_path().string();
  const std::string stem = fs::path(files_.json).stem().string();
  removeTemporaries(out, "." + stem + "_overlay.tmp");
  removeTemporaries(out, "." + stem + ".tmp-");
  removeTemporaries(files_.pts_dir, ".");
  for (const std::string& dir : files_.view_dirs) removeTemporaries(dir, "." + stem);
  std::error_code ec;
  if (state_.kind == RunState::kFresh) {
    std::optional<Json> earlier;
    if (fs::exists(files_.json, ec)) try {
        earlier = readVideoJsonHeader(files_.json);
      } catch (const Error&) {
      }
    if (earlier && earlier->contains("partial"))
      std::fprintf(stderr,
                   "aam25d-fit: warning: %s held a partial run of %s (%d frames); starting "
                   "over (--resume continues one)\n",
                   out.c_str(), video_.c_str(), (*earlier)["partial"].value("frames", 0));
    fs::remove(files_.log, ec);
    if (files_.view_dirs.empty()) fs::remove_all(files_.pts_dir, ec);
  }
  if (files_.view_dirs.empty()) {
    fs::create_directories(files_.pts_dir, ec);
    if (!fs::is_directory(files_.pts_dir, ec))
      throw Error(files_.pts_dir, "cannot create the folder");
  }
}

VideoRun::~VideoRun() = default;

std::optional<FrameLogContents> VideoRun::replay(const std::function<void(const Json&)>& each,
                                                 bool announce) {
  std::optional<FrameLogContents> replayed;
  std::error_code ec;
  if (state_.kind == RunState::kPartial && fs::exists(files_.log, ec))
    replayed = readFrameLog(files_.log, [&](const Json& j) {
      each(j);
      ++frames_;
    });
  log_ = std::make_unique<FrameLog>(files_.log, replayed ? replayed->good_bytes : 0);
  if (replayed && announce)
    std::printf("%s: resuming at frame %d%s\n", video_.c_str(), frames_,
                replayed->torn ? " (a torn last line of the log was dropped)" : "");
  return replayed;
}

void warnRunComplete(const std::string& video, const std::string& out_dir, int frames) {
  std::fprintf(stderr,
               "aam25d-fit: warning: %s is complete in %s already (%d frames); --resume "
               "leaves it as it is\n",
               video.c_str(), out_dir.c_str(), frames);
}

void VideoRun::writeState(const std::string& reason, const Json& summary) {
  Json j = header_;
  j["partial"] = {{"reason", reason}, {"frames", frames_}, {"frames_file", files_.log_name}};
  j["summary"] = summary;
  writeJsonFile(files_.json, j);
}

void VideoRun::start(const Json& summary) { writeState("running", summary); }

void VideoRun::append(const Json& record) {
  log_->append(record);
  ++frames_;
}

void VideoRun::stop(const std::string& reason, const Json& summary) {
  log_->sync();
  writeState(reason, summary);
}

void VideoRun::finish(const Json& summary) {
  log_->sync();
  log_.reset();
  writeFinishedVideoJson(files_.json, header_, summary, files_.log, frames_);
  std::error_code ec;
  fs::remove(files_.log, ec);
}

std::string frameName(const std::string& stem, int frame) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%06d", frame);
  return stem + buf;
}

std::string signalName(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
  }
  return "signal " + std::to_string(signal);
}

}  // namespace aam25d
