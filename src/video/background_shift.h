// The camera's image motion read from the static background of the video frames (ours, not in
// the paper; docs/pipeline.md, "Cameras from the background").
//
// A camera that only turns a little about its centre, or a crop window that moves over the
// frames of a static camera (Dynamic Human3.6M's protocol), moves the whole background by one
// image shift per frame: the static camera's principal point sits, in frame t, at frame 0's
// plus shift_px[t]. With that shift Stage IV can hold one camera still instead of letting every
// frame's camera turn, which the people's keypoints alone cannot tell from the people moving.
//
// Each frame is aligned with a key frame (renewed every key_frames frames, or after a shift of
// key_shift_fraction of the image): the shift is the translation that best aligns the
// background, every pixel outside the people's boxes (grown by a margin) and away from the
// image border (which moves with a crop). Lucas-Kanade for one translation over those pixels,
// on an image pyramid, from a whole-pixel search at the coarsest level; Huber weights on the
// coarse levels, Tukey's at the finest, so that a person without a box has no say. A key that
// no longer fits a frame hands over to the frame before it. The whole track fails, with the
// reason and the frames, on a background too small or too plain to follow, on a frame the
// shift does not explain, or when keys stop fitting too often: the parallax of a camera that
// travels, a zoom, a turn about the view axis. Deterministic.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

namespace glamr {

struct BackgroundShiftOptions {
  int border_px = 12;              // pixels this close to the image border are not used (a crop's edge moves with it)
  double person_margin_px = 12;    // people's boxes grown by this before they are masked
  int pyramid_levels = 4;          // coarse-to-fine levels (each halves the image) ...
  int finest_level = 1;            // ... down to this one (0: full resolution; 1: half, 4 times faster)
  double search_px = 48;           // whole-pixel search about the guess at the coarsest level, this far (full-size pixels)
  int max_iterations = 10;         // Gauss-Newton steps per level ...
  double min_step_px = 0.01;       // ... stopping at a step shorter than this (pixels of the level)
  // Frames are aligned with the last key frame; a frame becomes the key when it is this many
  // frames on, or shifted by this fraction of the image's smaller side.
  int key_frames = 30;
  double key_shift_fraction = 0.25;
  double huber_grey = 8;           // residuals above this many grey levels weigh less (Huber; coarse levels) ...
  double tukey_grey = 24;          // ... and at the finest level nothing above this (Tukey's biweight)
  int hold_frames = 5;             // a person without a box keeps the nearest frame's within this many frames ...
  double hold_growth_px = 6;       // ... grown by this much a frame (TrackSequenceBackground)
  int min_background_pixels = 2000;  // background pixels needed in a frame
  double min_texture = 1.0;        // smaller eigenvalue of the background's mean gradient structure tensor (grey^2 / px^2)
  // A frame fails below min_inlier_fraction of the background's pixels within huber_grey of the
  // shifted frame, or above max_residual_grey of weighted RMS residual. A key that fits a frame
  // with under rekey_inlier_fraction hands over to the frame before it; the whole track fails
  // when more than max_handover_fraction of the frames needed that (parallax: docs/pipeline.md).
  double min_inlier_fraction = 0.5;
  double max_residual_grey = 8;
  double rekey_inlier_fraction = 0.9;
  double max_handover_fraction = 0.07;
};

struct BackgroundShift {
  bool ok = false;
  std::string reason;        // why not (naming the frames), when !ok
  Eigen::MatrixXd shift_px;  // T x 2 (x, y): frame 0's background content moved by this in frame t; row 0 zero
  // Per frame tracked (up to a failure): the background's texture (structure tensor's smaller
  // eigenvalue), the fit's weighted RMS residual (grey levels) and its fraction of background
  // pixels within huber_grey.
  std::vector<double> texture, residual_grey, inlier_fraction;
  int handovers = 0;  // frames the key fitted worse than rekey_inlier_fraction
  std::vector<double> key_inlier_fraction;  // per frame: the fraction of its first fit, against the key before any hand-over
  double seconds = 0;
};

// An 8-bit grey image, rows x cols, row-major.
struct GreyImage {
  int rows = 0, cols = 0;
  std::vector<unsigned char> pixels;
};
// Frames come from a callback (frame t -> its image, asked for in order 0, 1, ...), so that the
// caller may read them one at a time. boxes[t]: the people's boxes in frame t (x0, y0, x1, y1
// in pixels; boxes with x1 <= x0 or y1 <= y0 are ignored). Throws on a frame of another size
// than frame 0, an empty one, or boxes for another number of frames.
BackgroundShift TrackBackgroundShift(int num_frames, const std::vector<std::vector<Eigen::Vector4d>>& boxes,
                                     const std::function<GreyImage(int)>& frame, const BackgroundShiftOptions& options);

// A benchmark sequence folder (glamr synth's layout, docs/dataset-format.md): its frames from
// frames/*.{jpg,jpeg,png} in name order (stb_image), or video.mp4 when there is no frames/
// folder (the ffmpeg program, at obs.npz's image_size), and the people's boxes from obs.npz's
// `bbox` (held over hidden frames: hold_frames). Not ok, with the reason, when the folder holds
// no frames or another number of them than `num_frames`; throws on a frame that cannot be read
// or a `bbox` of the wrong shape.
BackgroundShift TrackSequenceBackground(const std::string& seq_dir, int num_frames, const BackgroundShiftOptions& options);

}  // namespace glamr
