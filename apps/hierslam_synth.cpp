// hierslam_synth: writes a synthetic Replica-layout RGB-D sequence with semantic labels.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include <hierslam/class_list.h>
#include <hierslam/error.h>
#include <hierslam/synth.h>

#include "common/cli.h"

int main(int argc, char** argv) {
  using namespace hierslam;
  cli::Parser args("hierslam_synth",
                   "Renders a procedural indoor room along a hand-held-like trajectory and writes a "
                   "Replica-layout sequence\n(results/frame*.jpg, depth*.png, traj.txt, "
                   "semantic_class/, info_semantic.json, cam_params.json).");
  args.option("--out", "DIR", "folder to write the sequence into (created if missing)", "", true);
  args.option("--seq", "NAME", "sequence name: the files go to DIR/NAME/", "", true);
  args.option("--frames", "N", "number of frames", "100");
  args.option("--width", "W", "image width in pixels (8..16384)", "320");
  args.option("--height", "H", "image height in pixels (8..16384)", "240");
  args.option("--seed", "S", "seed of the scene and the trajectory (a non-negative integer)", "1");
  args.option("--classes", "FILE",
              "class list: plain list (one name a line), Replica info_semantic.json or ScanNet "
              "scannetv2-labels.combined.tsv (default: the built-in Replica list)");
  args.flag("--quiet", "no progress on stderr");
  args.parse(argc, argv);

  SynthOptions options;
  options.frames = static_cast<int>(args.get_int("--frames"));
  options.width = static_cast<int>(args.get_int("--width"));
  options.height = static_cast<int>(args.get_int("--height"));
  const long seed = args.get_int("--seed");
  if (seed < 0) args.fail("option --seed needs a non-negative integer, got " + args.get("--seed"));
  options.seed = static_cast<uint64_t>(seed);
  const std::string out = args.get("--out"), seq = args.get("--seq");
  try {
    if (args.has("--classes")) options.classes = read_class_list(args.get("--classes"));
    write_synth_sequence(options, out, seq, !args.get_switch("--quiet"));
  } catch (const Error& e) {
    std::cerr << "hierslam_synth: " << e.what() << "\n";
    return 1;
  }
  const size_t classes = options.classes.empty() ? builtin_replica_classes().size() : options.classes.size();
  std::printf("wrote %d frames of %dx%d, %zu classes (void included), to %s\n", options.frames,
              options.width, options.height, classes,
              (std::filesystem::path(out) / seq).string().c_str());
  return 0;
}
