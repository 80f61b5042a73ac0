#pragma once
// Image folders and multi-camera frame pairing. Camera folders name their frames with a
// trailing number ("subject1_Left_365.jpg", "Calibratie 1_L_137.jpg", "left01.jpg"); frames
// of different cameras pair by that number.
#include <string>
#include <vector>

namespace aam25d {

// Image files directly in `dir` (.jpg .jpeg .png .bmp .tif .tiff .ppm .pgm, any case; hidden
// files skipped), in natural order: digit runs compare as numbers, so frame 2 precedes frame 10.
// A missing folder, a file in place of a folder, or a folder without images is an Error naming it.
std::vector<std::string> listImages(const std::string& dir);

// The frame number of an image: the trailing integer of the file stem without leading zeros
// ("Calibratie 1_L_137.jpg" -> "137", "left01.jpg" -> "1", "x_000.png" -> "0"); a stem that
// does not end in a digit is its own key ("frontal.jpg" -> "frontal").
std::string frameKey(const std::string& path);

struct FrameGroup {
  std::string key;                  // frameKey shared by the images
  std::vector<std::string> images;  // one per folder, in the order given; "" where missing
};

// Pairs the images of several camera folders by frameKey, sorted by key (numbers numerically).
// Two images of one folder with the same key are an Error. Strict (allow_partial = false): every
// folder must hold the same frame set, else an Error names a folder and its unmatched files.
// allow_partial: frames present in at least two folders are kept (missing views are ""), the
// others are dropped; each drop or missing view adds a warning naming the file or folder.
// With a single folder every image is its own group.
std::vector<FrameGroup> pairFrames(const std::vector<std::string>& dirs, bool allow_partial,
                                   std::vector<std::string>* warnings = nullptr);

}  // namespace aam25d
