// Datasets: Frame (numpy views), Dataset readers, class lists, TUM trajectories, and the
// synthetic scene generator.
#include <hierslam/class_list.h>
#include <hierslam/dataset.h>
#include <hierslam/error.h>
#include <hierslam/semantics.h>
#include <hierslam/synth.h>

#include "common.h"

namespace hierslam::pyb {

namespace {

const char* kFrameDoc = R"doc(One RGB-D frame.

color (H, W, 3) float32 RGB in [0, 1], depth (H, W) float32 metres (0 = invalid), labels
(H, W) int32 class ids (None when the dataset has none) are writable numpy views of the
frame's own images: no copy, and a view keeps the frame alive. Assigning a property copies
the array in (a new size replaces the image; views taken before then no longer follow it).
gt_camera_to_world is the ground-truth pose (4, 4) float64 or None.)doc";

struct DatasetIterator {
  py::object dataset;  // keeps the dataset alive
  const Dataset* d;
  size_t next = 0;
};

Frame make_frame(const py::handle& color, const py::handle& depth, const Intrinsics& k, int index,
                 const py::handle& labels, const py::handle& gt, const py::handle& timestamp) {
  Frame f;
  f.index = index;
  f.color = image_from(color, "Frame: color", 3);
  f.depth = image_from(depth, "Frame: depth", 1, f.color.width, f.color.height);
  if (!labels.is_none()) f.labels = labels_from(labels, "Frame: labels", f.color.width, f.color.height);
  if (!gt.is_none()) f.gt_camera_to_world = pose_from(gt, "Frame: gt_camera_to_world");
  f.timestamp = timestamp.is_none() ? double(index) : timestamp.cast<double>();
  f.intrinsics = k;
  if (k.width != f.color.width || k.height != f.color.height)
    throw py::value_error("Frame: intrinsics: size " + std::to_string(k.width) + "x" + std::to_string(k.height) +
                          " does not match the colour image's " + std::to_string(f.color.width) + "x" +
                          std::to_string(f.color.height));
  return f;
}

Frame synth_frame(const SynthScene& scene, int i) {
  py::gil_scoped_release release;
  return scene.frame(i);
}

SynthOptions synth_options(int frames, int width, int height, uint64_t seed,
                           const std::optional<std::vector<ClassInfo>>& classes) {
  SynthOptions o;
  o.frames = frames, o.width = width, o.height = height, o.seed = seed;
  if (classes) o.classes = *classes;
  return o;
}


// Tree.decode: per embedding, ClassTree::decode, or decode_path with F's logits (path_head).
py::array_t<int32_t> decode_embeddings(const ClassTree& t, const py::handle& h, const std::string& decoder_name,
                                       const LinearHead* head) {
  TreeDecoder decoder;
  try {
    decoder = tree_decoder(decoder_name);
  } catch (const Error& e) {
    throw py::value_error(std::string("Tree.decode: ") + e.what());
  }
  if (decoder == TreeDecoder::PathWithHead && !head)
    throw py::value_error("Tree.decode: the path_head decoder needs F: pass head= (a LinearHead; run_slam's "
                          "on_step gets the run's)");
  if (head && (head->dims() != t.dims() || head->classes() != t.num_classes()))
    throw py::value_error("Tree.decode: head: F maps " + std::to_string(head->dims()) + " channels to " +
                          std::to_string(head->classes()) + " classes, the tree '" + t.name() + "' has " +
                          std::to_string(t.dims()) + " and " + std::to_string(t.num_classes()));
  py::array a = as_array(h, "Tree.decode: h");
  check_float_dtype(a, "Tree.decode: h");
  if (a.ndim() < 1 || a.shape(a.ndim() - 1) != t.dims())
    throw py::value_error("Tree.decode: h: expected shape (..., " + std::to_string(t.dims()) + "), got " +
                          shape_str(a));
  FloatArray f = FloatArray::ensure(a);
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim() - 1);
  shape.push_back(t.num_levels());
  py::array_t<int32_t> out(shape);
  const py::ssize_t n = t.dims() > 0 ? f.size() / t.dims() : 0;
  int32_t* o = out.mutable_data();
  const float* src = f.data();
  {
    py::gil_scoped_release release;
    std::vector<int> nodes(t.num_levels());
    std::vector<float> logits(head ? size_t(head->classes()) : 0);
    for (py::ssize_t i = 0; i < n; ++i) {
      const float* hi = src + i * t.dims();
      if (decoder == TreeDecoder::PathWithHead) {
        head->apply(hi, logits.data());
        t.decode_path(hi, logits.data(), nodes.data());
      } else {
        t.decode(hi, nodes.data(), decoder);
      }
      std::copy(nodes.begin(), nodes.end(), o + i * t.num_levels());
    }
  }
  return out;
}

// LinearHead(weights (K, D), bias (K,)): F from its parameters.
LinearHead make_linear_head(const py::handle& weights, const py::handle& bias) {
  py::array w = as_array(weights, "LinearHead: weights");
  if (w.ndim() != 2) throw py::value_error("LinearHead: weights: expected shape (K, D), got " + shape_str(w));
  const py::ssize_t K = w.shape(0), D = w.shape(1);
  FloatArray wf = float_array(weights, "LinearHead: weights", {K, D}, "(K, D)");
  FloatArray bf = float_array(bias, "LinearHead: bias", {K}, "(K,) = (" + std::to_string(K) + ",)");
  LinearHead head{static_cast<int>(D), static_cast<int>(K)};
  std::copy(wf.data(), wf.data() + K * D, head.parameters().begin());
  std::copy(bf.data(), bf.data() + K, head.parameters().begin() + K * D);
  return head;
}

py::array_t<float> head_weights(const LinearHead& head) {
  py::array_t<float> out({py::ssize_t(head.classes()), py::ssize_t(head.dims())});
  std::copy(head.weights(), head.weights() + size_t(head.classes()) * head.dims(), out.mutable_data());
  return out;
}

py::array_t<float> head_bias(const LinearHead& head) {
  py::array_t<float> out(py::ssize_t(head.classes()));
  std::copy(head.bias(), head.bias() + head.classes(), out.mutable_data());
  return out;
}

}  // namespace

void init_datasets(py::module_& m) {
  py::class_<ClassInfo>(m, "ClassInfo", "A dataset class: id (0 = void) and name.")
      .def(py::init([](int id, std::string name) { return ClassInfo{id, std::move(name)}; }), py::arg("id"),
           py::arg("name"))
      .def_readwrite("id", &ClassInfo::id, "Class id (the dataset's; 0 is void).")
      .def_readwrite("name", &ClassInfo::name, "Class name.")
      .def("__repr__", [](const ClassInfo& c) { return "ClassInfo(" + std::to_string(c.id) + ", '" + c.name + "')"; });
  m.def("read_class_list", &read_class_list, py::arg("path"),
        "Read a class list: a plain list (one name a line), a Replica info_semantic.json or a "
        "ScanNet scannetv2-labels.combined.tsv. Sorted by id, void 0 first.");
  m.def("builtin_replica_classes", &builtin_replica_classes,
        "The generator's built-in Replica-like class list (void + 101 classes).");

  // Class trees (semantics.h): the tree file of docs/formats.md, its codes and the top-down decode.
  py::class_<TreeNode>(m, "TreeNode", "A node of a class tree.")
      .def_readonly("id", &TreeNode::id, "Node id.")
      .def_readonly("name", &TreeNode::name, "Node name.")
      .def_readonly("level", &TreeNode::level, "Level (0 = the top nodes).")
      .def_readonly("parent", &TreeNode::parent, "Parent node id, -1 for a top node.")
      .def_readonly("index", &TreeNode::index, "Position among its siblings = its slot in its level's block.")
      .def("__repr__", [](const TreeNode& n) { return "TreeNode(" + std::to_string(n.id) + ", '" + n.name + "')"; });
  py::class_<TreeClass>(m, "TreeClass", "A dataset class and the leaf it maps to.")
      .def_readonly("id", &TreeClass::id, "Class id.")
      .def_readonly("name", &TreeClass::name, "Class name.")
      .def_readonly("leaf", &TreeClass::leaf, "Leaf node id.");
  py::class_<LinearHead>(m, "LinearHead",
      "F, the linear head of the semantics (D -> K): logits = weights @ h + bias, class index k = "
      "Tree.classes[k]. run_slam's on_step gets the run's after each mapping step; semantic_head.json "
      "holds the final one.")
      .def(py::init(&make_linear_head), py::arg("weights"), py::arg("bias"),
           "F from weights (K, D) and bias (K,) (copied).")
      .def_property_readonly("dims", &LinearHead::dims, "D, the embedding channels.")
      .def_property_readonly("classes", &LinearHead::classes, "K, the classes.")
      .def_property_readonly("weights", &head_weights, "W (K, D) float32 (a copy).")
      .def_property_readonly("bias", &head_bias, "b (K,) float32 (a copy).")
      .def("__repr__", [](const LinearHead& h) {
        return "LinearHead(dims=" + std::to_string(h.dims()) + ", classes=" + std::to_string(h.classes()) + ")";
      });
  py::class_<ClassTree>(m, "Tree",
      "A class hierarchy (docs/formats.md, \"Class-tree file\", data/trees/*.json): D = sum(levels) semantic "
      "channels, one block per level; encode gives a class's target code, decode the top-down "
      "root-to-leaf path of an embedding.")
      .def(py::init<>(), "The empty tree (D = 0).")
      .def_static("load", &ClassTree::load, py::arg("path"),
                  "Read and validate a tree file (hierslam.Error names the file and node at fault).")
      .def_static("parse", &ClassTree::parse, py::arg("json_text"), py::arg("source") = "tree",
                  "The same from JSON text.")
      .def_static("flat", &ClassTree::flat, py::arg("classes"), py::arg("name") = "flat",
                  "The one-level tree of a class list (D = K): the flat mode.")
      .def_property_readonly("name", &ClassTree::name, "The tree's name.")
      .def_property_readonly("levels", &ClassTree::levels, "n_l per level (root side first).")
      .def_property_readonly("num_levels", &ClassTree::num_levels, "Number of levels L.")
      .def_property_readonly("dims", &ClassTree::dims, "D = sum of the level sizes.")
      .def_property_readonly("num_classes", &ClassTree::num_classes, "K, the number of classes.")
      .def_property_readonly("nodes", &ClassTree::nodes, "The nodes in file order.")
      .def_property_readonly("classes", &ClassTree::classes, "The classes sorted by id.")
      .def("level_offset", &ClassTree::level_offset, py::arg("level"), "Where level l's block starts.")
      .def("children", &ClassTree::children, py::arg("node_id"), "Child node ids (-1: the top nodes).")
      .def("class_path", [](const ClassTree& t, int id) {
             const int k = t.class_index(id);
             if (k < 0) throw py::value_error("Tree.class_path: class_id: unknown class id " + std::to_string(id));
             return t.class_path(k);
           }, py::arg("class_id"), "Root-to-leaf node ids of a class id.")
      .def("leaf_class", &ClassTree::leaf_class, py::arg("node_id"), "The class id of a leaf node (-1: none).")
      .def("encode",
           [](const ClassTree& t, const py::handle& ids) {
             py::array a = as_array(ids, "Tree.encode: class_ids");
             const char k = dtype_kind(a.dtype());
             if (k != 'i' && k != 'u') throw py::type_error("Tree.encode: class_ids: expected integers");
             auto c = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
             std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
             shape.push_back(t.dims());
             py::array_t<float> out(shape);
             float* o = out.mutable_data();
             for (py::ssize_t i = 0; i < c.size(); ++i) {
               const std::vector<float> code = t.encode(static_cast<int>(c.data()[i]));
               std::copy(code.begin(), code.end(), o + i * t.dims());
             }
             return out;
           },
           py::arg("class_ids"),
           "Target codes of class ids (an int or an array of any shape): (..., D) float32, per "
           "level 1 at the slot of the class path's node. Unknown ids raise hierslam.Error.")
      .def("decode", &decode_embeddings, py::arg("h"), py::arg("decoder") = "path", py::kw_only(),
           py::arg("head") = static_cast<const LinearHead*>(nullptr),
           "Decode embeddings h (..., D) to root-to-leaf node ids (..., L) int32. decoder \"path\" "
           "(default): the path with the largest sum of its slots' values, the most probable path "
           "under the per-level softmaxes the loss trains; \"greedy\": top down, the argmax among "
           "the chosen parent's children at each level; \"path_head\": the path with F's logits "
           "added at its leaf class, which needs `head` (a LinearHead of this tree: D inputs, K "
           "classes; run_slam's on_step gets the run's). The class id of a path is "
           "leaf_class(path[-1]).")
      .def("__repr__", [](const ClassTree& t) {
        return "Tree(name='" + t.name() + "', levels=" + std::to_string(t.num_levels()) + ", dims=" +
               std::to_string(t.dims()) + ", classes=" + std::to_string(t.num_classes()) + ")";
      });

  py::class_<Frame>(m, "Frame", kFrameDoc)
      .def(py::init(&make_frame), py::arg("color"), py::arg("depth"), py::arg("intrinsics"), py::kw_only(),
           py::arg("index") = 0, py::arg("labels") = py::none(), py::arg("gt_camera_to_world") = py::none(),
           py::arg("timestamp") = py::none(),
           "A frame from arrays (copied in): color (H, W, 3) in [0, 1], depth (H, W) metres, "
           "labels (H, W) ints or None, gt_camera_to_world (4, 4) or None. `index` must be the "
           "frame's position in the sequence when it is given to Slam.step.")
      .def_readwrite("index", &Frame::index, "Position in the dataset (after stride and max_frames).")
      .def_readwrite("timestamp", &Frame::timestamp, "The dataset's timestamp (TUM), else the index.")
      .def_readwrite("intrinsics", &Frame::intrinsics, "Intrinsics of the frame as delivered.")
      .def_property("color",
           [](py::object self) { return image_view(self.cast<Frame&>().color, self, true); },
           [](Frame& f, const py::handle& v) { f.color = image_from(v, "Frame.color", 3); },
           "(H, W, 3) float32 view, RGB in [0, 1].")
      .def_property("depth",
           [](py::object self) { return image_view(self.cast<Frame&>().depth, self, true); },
           [](Frame& f, const py::handle& v) { f.depth = image_from(v, "Frame.depth", 1); },
           "(H, W) float32 view, metres; 0 where invalid.")
      .def_property("labels",
           [](py::object self) -> py::object {
             Frame& f = self.cast<Frame&>();
             if (f.labels.empty()) return py::none();
             return image_view(f.labels, self, true);
           },
           [](Frame& f, const py::handle& v) {
             if (v.is_none()) f.labels = {};
             else f.labels = labels_from(v, "Frame.labels", f.color.width, f.color.height);
           },
           "(H, W) int32 view of class ids (0 = void), or None.")
      .def_property("gt_camera_to_world",
           [](const Frame& f) -> py::object {
             if (!f.gt_camera_to_world) return py::none();
             return pose_to_numpy(*f.gt_camera_to_world);
           },
           [](Frame& f, const py::handle& v) {
             if (v.is_none()) f.gt_camera_to_world.reset();
             else f.gt_camera_to_world = pose_from(v, "Frame.gt_camera_to_world");
           },
           "Ground-truth camera-to-world pose (4, 4) float64 (a copy), or None.")
      .def_property_readonly("width", [](const Frame& f) { return f.color.width; }, "Image width.")
      .def_property_readonly("height", [](const Frame& f) { return f.color.height; }, "Image height.")
      .def("__repr__", [](const Frame& f) {
        return "Frame(index=" + std::to_string(f.index) + ", " + std::to_string(f.color.width) + "x" +
               std::to_string(f.color.height) + (f.labels.empty() ? "" : ", labels") +
               (f.gt_camera_to_world ? ", gt" : "") + ")";
      });

  py::class_<DatasetIterator>(m, "_DatasetIterator")
      .def("__iter__", [](DatasetIterator& it) -> DatasetIterator& { return it; })
      .def("__next__", [](DatasetIterator& it) {
        if (it.next >= it.d->size()) throw py::stop_iteration();
        const size_t i = it.next++;
        py::gil_scoped_release release;
        return it.d->load(i);
      });

  py::class_<Dataset>(m, "Dataset",
      "An RGB-D sequence (Replica, ScanNet, TUM RGB-D or ICL-NUIM) read frame by frame: "
      "len(d), d[i] (a Frame; negative indices count from the end), iteration.")
      .def_property_readonly("kind", &Dataset::kind, "\"replica\", \"scannet\", \"tum\" or \"icl\".")
      .def_property_readonly("path", &Dataset::path, "The sequence folder.")
      .def_property_readonly("intrinsics", &Dataset::intrinsics, "Intrinsics of the frames as delivered.")
      .def_property_readonly("has_labels", &Dataset::has_labels, "Whether frames carry label images.")
      .def_property_readonly("classes", &Dataset::classes, "The class list (empty when there is none).")
      .def_property_readonly("notes", &Dataset::notes,
                             "What opening the sequence accepted with a remark: poses projected onto the nearest "
                             "rigid transform, default intrinsics.")
      .def("__len__", &Dataset::size)
      .def("__getitem__",
           [](const Dataset& d, py::ssize_t i) {
             const py::ssize_t n = static_cast<py::ssize_t>(d.size());
             if (i < 0) i += n;
             if (i < 0 || i >= n) throw py::index_error("Dataset: frame index out of range");
             py::gil_scoped_release release;
             return d.load(static_cast<size_t>(i));
           },
           py::arg("i"))
      .def("__iter__", [](py::object self) { return DatasetIterator{self, &self.cast<const Dataset&>(), 0}; })
      .def("load",
           [](const Dataset& d, size_t i) {
             py::gil_scoped_release release;
             return d.load(i);
           },
           py::arg("i"), "Read frame i (raises hierslam.Error naming the file on a bad file).")
      .def("ground_truth",
           [](const Dataset& d, size_t i) -> py::object {
             auto T = d.ground_truth(i);
             if (!T) return py::none();
             return pose_to_numpy(*T);
           },
           py::arg("i"), "Frame i's ground-truth camera-to-world pose (4, 4), or None, without reading images.")
      .def("timestamp", &Dataset::timestamp, py::arg("i"), "Frame i's timestamp.")
      .def("__repr__", [](const Dataset& d) {
        return "Dataset(kind='" + d.kind() + "', path='" + d.path() + "', frames=" + std::to_string(d.size()) + ")";
      });

  m.def("open_dataset",
        [](const std::string& kind, const std::string& root, const std::string& sequence, double downscale,
           int crop_edge, int stride, int max_frames, bool load_labels) {
          DatasetOptions o;
          o.downscale = downscale, o.crop_edge = crop_edge, o.stride = stride, o.max_frames = max_frames;
          o.load_labels = load_labels;
          return open_dataset(kind, root, sequence, o);
        },
        py::arg("kind"), py::arg("root"), py::arg("sequence"), py::kw_only(), py::arg("downscale") = 1.0,
        py::arg("crop_edge") = 0, py::arg("stride") = 1, py::arg("max_frames") = -1, py::arg("load_labels") = true,
        "Open <root>/<sequence> as a dataset of `kind` (\"replica\", \"scannet\", \"tum\", \"icl\"). "
        "downscale resizes every image (depth and labels by nearest neighbour) after cropping "
        "crop_edge pixels off every border; every stride-th image, at most max_frames (-1: all). "
        "Raises hierslam.Error saying where it looked when the sequence is missing.");

  py::class_<StampedPose>(m, "StampedPose", "A timestamped camera-to-world pose (TUM trajectory line).")
      .def(py::init([](double t, const py::handle& T) {
             return StampedPose{t, pose_from(T, "StampedPose: camera_to_world")};
           }),
           py::arg("timestamp"), py::arg("camera_to_world"))
      .def_readwrite("timestamp", &StampedPose::timestamp, "Seconds (or the frame index).")
      .def_property("camera_to_world", [](const StampedPose& p) { return pose_to_numpy(p.camera_to_world); },
                    [](StampedPose& p, const py::handle& T) { p.camera_to_world = pose_from(T, "StampedPose.camera_to_world"); },
                    "(4, 4) float64 camera-to-world pose.");
  m.def("read_tum_trajectory", &read_tum_trajectory, py::arg("path"),
        "Read a TUM trajectory (`timestamp tx ty tz qx qy qz qw`, camera-to-world).");
  m.def("write_tum_trajectory", &write_tum_trajectory, py::arg("path"), py::arg("poses"),
        "Write StampedPoses as a TUM trajectory.");

  // The generator.
  py::class_<SynthView>(m, "SynthView", "One ray-cast view of the synthetic scene (arrays are copies).")
      .def_property_readonly("color", [](const SynthView& v) { return image_to_numpy(ImageF(v.color), true); },
                             "(H, W, 3) float32 RGB in [0, 1].")
      .def_property_readonly("depth", [](const SynthView& v) { return image_to_numpy(ImageF(v.depth), true); },
                             "(H, W) float32 metres (0: no surface).")
      .def_property_readonly("labels", [](const SynthView& v) { return image_to_numpy(ImageI32(v.labels), true); },
                             "(H, W) int32 class ids.")
      .def_property_readonly("camera_to_world", [](const SynthView& v) { return pose_to_numpy(v.camera_to_world); },
                             "(4, 4) float64 pose of the view.");

  py::class_<SynthScene>(m, "SynthScene",
      "The procedural indoor scene of hierslam_synth and its ray caster (same options, same images).")
      .def(py::init([](int frames, int width, int height, uint64_t seed,
                       const std::optional<std::vector<ClassInfo>>& classes) {
             py::gil_scoped_release release;
             return std::make_unique<SynthScene>(synth_options(frames, width, height, seed, classes));
           }),
           py::kw_only(), py::arg("frames") = 100, py::arg("width") = 320, py::arg("height") = 240,
           py::arg("seed") = 1, py::arg("classes") = py::none(),
           "Build the scene for a trajectory of `frames` frames at width x height (each side "
           "8..16384); classes: a ClassInfo list (None: the built-in Replica-like list).")
      .def_property_readonly("frames", [](const SynthScene& s) { return s.options().frames; }, "Frames of the trajectory.")
      .def_property_readonly("intrinsics", &SynthScene::intrinsics, "Intrinsics of the generated camera.")
      .def_property_readonly("classes", &SynthScene::classes, "The class list of the scene (void 0 first).")
      .def("camera_to_world", [](const SynthScene& s, int i) { return pose_to_numpy(s.camera_to_world(i)); },
           py::arg("frame"), "Pose (4, 4) of frame i on the trajectory (defined for any i).")
      .def("render",
           [](const SynthScene& s, int i) {
             py::gil_scoped_release release;
             return s.render(i);
           },
           py::arg("frame"), "Ray-cast frame i: a SynthView.")
      .def("render_pose",
           [](const SynthScene& s, const py::handle& T) {
             const Mat4 pose = pose_from(T, "SynthScene.render_pose: camera_to_world");
             py::gil_scoped_release release;
             return s.render_pose(pose);
           },
           py::arg("camera_to_world"), "Ray-cast the scene from any camera-to-world pose.")
      .def("frame", &synth_frame, py::arg("i"),
           "Frame i as a Frame (colour, depth, labels, ground truth, intrinsics), as the Replica "
           "reader would give it, without writing files (no JPEG/PNG quantisation).")
      .def("__len__", [](const SynthScene& s) { return s.options().frames; });

  m.def("write_synth_sequence",
        [](const std::string& out_dir, const std::string& seq, int frames, int width, int height, uint64_t seed,
           const std::optional<std::vector<ClassInfo>>& classes, bool progress) {
          const SynthOptions o = synth_options(frames, width, height, seed, classes);
          py::gil_scoped_release release;
          write_synth_sequence(o, out_dir, seq, progress);
          return out_dir;
        },
        py::arg("out_dir"), py::arg("seq"), py::kw_only(), py::arg("frames") = 100, py::arg("width") = 320,
        py::arg("height") = 240, py::arg("seed") = 1, py::arg("classes") = py::none(), py::arg("progress") = false,
        "Write a generated Replica-layout sequence to <out_dir>/<seq>/ (as hierslam_synth; same "
        "options, same bytes) and return out_dir; open it with open_dataset(\"replica\", out_dir, seq).");
}

}  // namespace hierslam::pyb
