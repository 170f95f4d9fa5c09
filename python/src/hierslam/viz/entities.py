"""The entity paths of a hierslam recording (docs/python.md, "Viewer"), in one place so that the
live logger, the run-folder reader and the tests agree."""

TIMELINE = "frame"                       # sequence timeline: the frame index

CAMERA = "world/camera"                  # Transform3D (camera-to-world) + Pinhole, every frame
PATH_ESTIMATE = "world/path/estimate"    # LineStrips3D: camera centres so far
PATH_GROUND_TRUTH = "world/path/ground_truth"  # LineStrips3D (static)
MAP = "world/map"                        # Points3D: Gaussians' centres, colours, radii
MAP_LEVELS = "world/map_levels"          # AnnotationContext of the tree's nodes (static)
MAP_LEVEL = MAP_LEVELS + "/level_{}"     # Points3D per level, class ids = node ids

INPUT_COLOR = "images/input/color"       # Image
INPUT_DEPTH = "images/input/depth"       # DepthImage (metres) or Image (a colourised panel tile)
RENDER_COLOR = "images/render/color"
RENDER_DEPTH = "images/render/depth"

CLASSES = "semantics/classes"            # AnnotationContext of the classes (static)
LABELS = CLASSES + "/labels"             # SegmentationImage of class ids
PREDICTION = CLASSES + "/prediction"     # SegmentationImage of class ids
LEVELS = "semantics/levels"              # AnnotationContext of the tree's nodes (static)
LEVEL = LEVELS + "/level_{}"             # SegmentationImage of node ids

TRACKING_LOSS = "stats/tracking/loss"
TRACKING_ITERATIONS = "stats/tracking/iterations"
GAUSSIANS = "stats/map/gaussians"
KEYFRAMES = "stats/map/keyframes"
SECONDS_PER_FRAME = "stats/time/seconds_per_frame"
EVENTS = "events"                        # TextLog: tracking failures (WARN), mapping steps
METRICS = "run/metrics"                  # TextDocument: metrics.json (static)
