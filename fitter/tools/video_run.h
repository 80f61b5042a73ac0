#pragma once
// The files of one tracked video in aam25d-fit's output folder, written so that a run of any
// length holds bounded memory and a stopped run keeps what it finished:
//   VIDEO.frames.jsonl  each frame's record appended as the frame finishes (one JSON object per
//                       line, handed to the OS per frame, synced to disk at least every second);
//   VIDEO.json          while the run is unfinished: the run's identity and "partial" (how far
//                       it got and why it stopped); once the video is done: the identity, the
//                       summary and every frame, streamed from the log line by line, and the log
//                       removed;
//   VIDEO_pts/          one .pts per frame, each written atomically as the frame finishes.
// A partial run is continued from its log (aam25d-fit --resume). VideoRun is that lifecycle,
// the same for a one-view video and a rig's synchronised videos.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fitter/automatic_start.h"
#include "fitter/types.h"

namespace aam25d {

struct VideoRunFiles {
  VideoRunFiles(const std::string& out_dir, const std::string& stem);
  std::string json, log, pts_dir, overlay;
  std::string log_name;  // the log's file name, as VIDEO.json refers to it
  // A rig's videos: the per-view folders that hold the frames' landmark files and overlays
  // (then there is no pts_dir of its own).
  std::vector<std::string> view_dirs;
};

// Appends records to a video's frame log.
class FrameLog {
 public:
  // Opens `path`, keeping its first `keep_bytes` bytes (0: a new log; a resumed run: its
  // complete lines). Throws Error naming the path.
  FrameLog(const std::string& path, std::uintmax_t keep_bytes);
  ~FrameLog();
  FrameLog(const FrameLog&) = delete;
  FrameLog& operator=(const FrameLog&) = delete;
  // One line in one write(2), so that a killed process leaves whole lines; synced to the disk
  // when the last sync is a second old.
  void append(const nlohmann::json& record);
  void sync();  // to the disk now (a signal stopped the run, or the video ended)

 private:
  std::string path_;
  int fd_ = -1;
  std::chrono::steady_clock::time_point last_sync_;
};

struct FrameLogContents {
  int frames = 0;                 // the records of frames 0 .. frames - 1, in order
  std::uintmax_t good_bytes = 0;  // their lines' length
  bool torn = false;              // a torn last line followed them (left out)
};

// Reads a frame log line by line, calling each(record) on each complete record. A last line
// without its newline, or one that does not parse, is what a kill or a power cut in the middle
// of a write leaves: it is left out (FrameLogContents::torn) and the run redoes that frame. A
// line before the last that does not parse, or a record of the wrong frame, is corruption:
// Error naming the file and the line.
FrameLogContents readFrameLog(const std::string& path,
                              const std::function<void(const nlohmann::json&)>& each);

// VIDEO.json of a finished video: `header`'s fields, "summary", then "frames": the first `frames`
// records of the log, copied line by line (nothing held in memory); written atomically.
void writeFinishedVideoJson(const std::string& path, const nlohmann::json& header,
                            const nlohmann::json& summary, const std::string& log, int frames);

// VIDEO.json without its "frames" (a finished video's can be hundreds of megabytes; they are
// parsed past, not kept): the identity, "partial", the summary. Throws Error naming the file
// when it cannot be read or is not JSON.
nlohmann::json readVideoJsonHeader(const std::string& path);

// The first field in which two runs' identities ("run" objects of VIDEO.json) differ, said for
// a user ("model: ... (this run: ...)"); nullopt when they agree.
std::optional<std::string> runMismatch(const nlohmann::json& stored, const nlohmann::json& current);

// --resume: where a video's run stands in OUT, and its VIDEO.json as read (without frames).
struct RunState {
  enum Kind { kFresh, kPartial, kComplete } kind = kFresh;
  nlohmann::json stored;  // kPartial, kComplete
};

// The part of a run's identity every video run has: the model (by its file's checksum and
// size, wherever it lies now), the fit's parameters, how it starts, --frames. A front end adds
// its videos and its own options.
nlohmann::json runIdentityOf(const std::string& model_path, const Params& params,
                             const StartOptions& start, const std::optional<int>& frames_limit);

// --resume's checks of the run of `video` in `files` against this run's `identity` (what its
// results depend on: the model, the video or videos, the options): a run that is not there, of
// another version, of another identity, or whose log is missing is an Error naming the file.
RunState storedRunState(const VideoRunFiles& files, const std::string& video,
                        const std::string& out_dir, const nlohmann::json& identity);

// One video run in its files, from the start or continued: the finished frames are replayed
// from the log, each new frame appended as it finishes, and the run ends stopped (its state
// kept for --resume) or finished (VIDEO.json complete, the log removed).
class VideoRun {
 public:
  // Prepares the files: a fresh run removes an earlier run's log and VIDEO_pts/ (warning of a
  // partial one); either kind removes what a killed run left half-written. `header`: VIDEO.json's
  // fields besides "partial", "summary" and "frames". `video` names the input in messages.
  VideoRun(VideoRunFiles files, nlohmann::json header, const RunState& state,
           const std::string& video);
  ~VideoRun();
  VideoRun(const VideoRun&) = delete;
  VideoRun& operator=(const VideoRun&) = delete;

  // A partial run's finished frames, each(record) in order, then the log opened after them;
  // nullopt when there was no log to replay (a fresh run). `announce`: say on stdout where the
  // run resumes. Called once, before start().
  std::optional<FrameLogContents> replay(const std::function<void(const nlohmann::json&)>& each,
                                         bool announce);
  // VIDEO.json says the run is running, with its counts so far.
  void start(const nlohmann::json& summary);
  // A finished frame's record.
  void append(const nlohmann::json& record);
  int frames() const { return frames_; }
  // A signal stopped the run: the log synced, VIDEO.json partial with `reason` (the signal).
  void stop(const std::string& reason, const nlohmann::json& summary);
  // The run is over: VIDEO.json holds the summary and every frame; the log is gone.
  void finish(const nlohmann::json& summary);

  nlohmann::json& header() { return header_; }
  const VideoRunFiles& files() const { return files_; }
  bool resumed() const { return state_.kind == RunState::kPartial; }

 private:
  void writeState(const std::string& reason, const nlohmann::json& summary);
  VideoRunFiles files_;
  nlohmann::json header_;
  RunState state_;
  std::string video_;
  std::unique_ptr<FrameLog> log_;
  int frames_ = 0;
};

// The warning for a video --resume finds complete in `out_dir` (`frames` of them): it is left.
void warnRunComplete(const std::string& video, const std::string& out_dir, int frames);

// A frame's output name: STEM_000123.
std::string frameName(const std::string& stem, int frame);

// "SIGINT", "SIGTERM", "SIGHUP" (a stopped run's "partial" reason), else "signal N".
std::string signalName(int signal);

}  // namespace aam25d
