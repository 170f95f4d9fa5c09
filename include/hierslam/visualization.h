#pragma once
// Pictures people look at: colour and depth renders as PNG files, and panels that put a
// render beside its input.
#include <string>
#include <vector>

#include <Eigen/Core>

#include <hierslam/image.h>

namespace hierslam {

/// RGB in [0, 1] (W x H x 3) to an 8-bit PNG.
void save_color_png(const std::string& path, const ImageF& rgb);
/// Depth in metres (W x H x 1) through the turbo colour map over [0, max_depth]; 0 is black.
void save_depth_png(const std::string& path, const ImageF& depth, float max_depth);
/// The colour-mapped depth as an RGB image in [0, 1] (for panels).
ImageF colorize_depth(const ImageF& depth, float max_depth);
/// Images of the same height side by side (W_total x H x 3), each optionally labelled in its
/// top-left corner; written as PNG.
void save_panel_png(const std::string& path, const std::vector<ImageF>& images,
                    const std::vector<std::string>& labels = {});
/// Images of ids (class or tree-node ids) of the same height side by side, as one 16-bit
/// single-channel PNG (W_total x H): the ids behind a colourised panel, for readers that need
/// them. Ids outside [0, 65534] are written as 65535.
void save_id_panel_png(const std::string& path, const std::vector<ImageI32>& images);

/// A top view of camera centres: the estimate and (when not empty) the ground truth, drawn in
/// the plane of the trajectory's two main directions, with a metre scale. Written as PNG.
void save_trajectory_plot(const std::string& path, const std::vector<Eigen::Vector3d>& estimate,
                          const std::vector<Eigen::Vector3d>& ground_truth,
                          const std::string& title = "");

/// One line of save_line_plot: y against x (same lengths), named in the legend.
struct PlotSeries {
  std::string name;
  std::vector<double> x, y;
};
/// The series as lines on shared axes from 0 to their maxima (round ticks, labelled), each in
/// its own colour, with a legend; written as PNG. Throws, naming the file, on series of unequal
/// lengths, values that are not finite, or no points at all.
void save_line_plot(const std::string& path, const std::vector<PlotSeries>& series,
                    const std::string& title = "", const std::string& x_label = "",
                    const std::string& y_label = "");

}  // namespace hierslam
