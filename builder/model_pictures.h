#pragma once
// Pictures of a model for people: the shape modes as in the paper's figure 2, the mean
// appearance and eigen-images, and the mean 3D mesh as OBJ and PLY (MeshLab, Blender).
#include <string>
#include <vector>

#include "common/model.h"

namespace aam25d {

// Writes into `dir` (created if missing) and returns the files written:
// shape_modes.png, mean_appearance.png, appearance_mode_K.png (first few), mean_shape.obj,
// mean_shape.ply. A feature model's appearance pictures show its channels side by side. Every
// file is written atomically.
std::vector<std::string> writeModelPictures(const Model& model, const std::string& dir,
                                            int appearance_modes = 4);

}  // namespace aam25d
