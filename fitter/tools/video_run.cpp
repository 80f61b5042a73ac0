#include "fitter/tools/video_run.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"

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
