/*
 * libgridlight: the stable C ABI of the Gridlight AR SDK.
 *
 * C99, also valid C++. Everything here is binary-compatible across releases of the same major
 * version:
 *  - Objects are opaque handles, made by *_create / *_load and released by *_destroy;
 *    destroy(NULL) does nothing.
 *  - Every function that can fail returns an int32_t status (GRIDLIGHT_OK = 0 or a
 *    GRIDLIGHT_ERROR_* code; the values are fixed and only ever appended to). The detail of the
 *    last failure on the calling thread is in gridlight_last_error_message().
 *  - Option structs start with `uint32_t struct_size`; initialise them with their *_INIT macro.
 *    The library accepts structs from older headers (smaller struct_size: the missing fields take
 *    their defaults) and rejects a larger struct whose unknown tail is not all zero.
 *  - No enum types and no growing structs are passed by value; the few value types passed by
 *    pointer without struct_size (image view, pose, intrinsics) are frozen forever.
 *  - No C++ exception crosses this boundary, and no function aborts the host process.
 *
 * Threading: a handle (rig, session, renderer, ...) may be used by one thread at a time;
 * different handles may be used concurrently from different threads. Callbacks fire on the thread
 * that made the call that triggers them, before that call returns.
 *
 * Pixels follow OpenCV: 0-based, (0,0) is the centre of the top-left pixel. Poses are
 * cam_from_world in OpenCV camera axes (x right, y down, z forward), in the rig's units.
 */
#ifndef GRIDLIGHT_GRIDLIGHT_H_
#define GRIDLIGHT_GRIDLIGHT_H_

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#define GRIDLIGHT_API
#else
#define GRIDLIGHT_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Versions --------------------------------------------------------------------------- */

#define GRIDLIGHT_VERSION_MAJOR 0
#define GRIDLIGHT_VERSION_MINOR 4
#define GRIDLIGHT_VERSION_PATCH 0
/* major * 10000 + minor * 100 + patch, of the header the app was compiled with. */
#define GRIDLIGHT_HEADER_VERSION \
  (GRIDLIGHT_VERSION_MAJOR * 10000 + GRIDLIGHT_VERSION_MINOR * 100 + GRIDLIGHT_VERSION_PATCH)

/* The version of the library loaded at run time, in the GRIDLIGHT_HEADER_VERSION encoding. */
GRIDLIGHT_API int32_t gridlight_runtime_version(void);
/* "0.2.0": the runtime version as text (static storage). */
GRIDLIGHT_API const char* gridlight_runtime_version_string(void);

/* ---- Status codes (fixed values, append-only) ------------------------------------------- */

#define GRIDLIGHT_OK 0
#define GRIDLIGHT_ERROR_INVALID_ARGUMENT 1 /* NULL, bad size or stride, NaN, out-of-range value */
#define GRIDLIGHT_ERROR_STRUCT_SIZE 2      /* struct_size too small or an unknown non-zero tail */
#define GRIDLIGHT_ERROR_FILE 3             /* missing, unreadable or malformed file */
#define GRIDLIGHT_ERROR_INVALID_STATE 4    /* called in the wrong state (e.g. track before scan) */
#define GRIDLIGHT_ERROR_NOT_IMPLEMENTED 5  /* a stage this build does not have yet */
#define GRIDLIGHT_ERROR_CANCELLED 6        /* a progress callback asked to stop */
#define GRIDLIGHT_ERROR_BUFFER_TOO_SMALL 7 /* caller buffer too small; the needed size is reported */
#define GRIDLIGHT_ERROR_OUT_OF_MEMORY 8
#define GRIDLIGHT_ERROR_INTERNAL 9         /* a bug in Gridlight: please report the message */
/* Outcomes of gridlight_source_read() that a capture loop handles (no frame was delivered): */
#define GRIDLIGHT_ERROR_TIMEOUT 10         /* no frame within the timeout; the source keeps running */
#define GRIDLIGHT_ERROR_END_OF_STREAM 11   /* a finite source has delivered every frame */
#define GRIDLIGHT_ERROR_DEVICE_LOST 12     /* the camera went away; the source is closed, reopen it */

/* A short, static description of a status code ("invalid argument"); never NULL. */
GRIDLIGHT_API const char* gridlight_status_string(int32_t status);
/* The message of the last failed call on this thread ("" when none). Valid until the next call
 * into the library on this thread. */
GRIDLIGHT_API const char* gridlight_last_error_message(void);

/* ---- Logging ---------------------------------------------------------------------------- */

#define GRIDLIGHT_LOG_DEBUG 0
#define GRIDLIGHT_LOG_INFO 1
#define GRIDLIGHT_LOG_WARNING 2
#define GRIDLIGHT_LOG_ERROR 3

typedef void (*gridlight_log_callback)(int32_t level, const char* message, void* user_data);
/* Routes library messages at `min_level` and above to `callback` (NULL: silence, the default).
 * Process-wide; the callback runs on the thread whose call logs. */
GRIDLIGHT_API int32_t gridlight_set_log_callback(gridlight_log_callback callback, void* user_data, int32_t min_level);

/* ---- Frozen value types ----------------------------------------------------------------- */

#define GRIDLIGHT_PIXEL_GRAY8 1
#define GRIDLIGHT_PIXEL_BGR8 2
#define GRIDLIGHT_PIXEL_RGB8 3
#define GRIDLIGHT_PIXEL_RGBA8 4
#define GRIDLIGHT_PIXEL_YUYV 5 /* 4:2:2, 2 bytes per pixel, even width */

/* A view of pixels owned by the caller. stride_bytes >= width * bytes per pixel. */
typedef struct gridlight_image_view {
  const void* data;
  int32_t width;
  int32_t height;
  int32_t stride_bytes;
  int32_t pixel_format; /* GRIDLIGHT_PIXEL_* */
  double timestamp;     /* seconds, any epoch; carried through to results */
} gridlight_image_view;

/* A rigid transform: X_target = rotation * X_source + translation (rotation row-major). */
typedef struct gridlight_pose {
  double rotation[9];
  double translation[3];
} gridlight_pose;

/* Pinhole intrinsics with OpenCV distortion (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]]). */
typedef struct gridlight_intrinsics {
  int32_t width;
  int32_t height;
  double fx, fy, cx, cy;
  int32_t distortion_count; /* 0, 4, 5, 8 or 12 */
  int32_t reserved;         /* must be 0 */
  double distortion[12];
} gridlight_intrinsics;

/* The column-major 4x4 OpenGL view matrix (OpenGL eye axes) of a cam_from_world pose. */
GRIDLIGHT_API int32_t gridlight_pose_to_gl_view(const gridlight_pose* cam_from_world, float out_matrix[16]);

/* ---- Rig -------------------------------------------------------------------------------- */

typedef struct gridlight_rig gridlight_rig;

/* Loads a rig file (Gridlight YAML, ProCamCalib calibration.yml, or OpenCV stereo naming; the
 * format is detected). Projector and camera sizes may be given for formats that lack them
 * (0 = from the file, or from calib-info.yml beside it). */
GRIDLIGHT_API int32_t gridlight_rig_load(const char* path, int32_t projector_width, int32_t projector_height,
                                         gridlight_rig** out_rig);
/* The virtual rig's default: the thesis camera and projector. */
GRIDLIGHT_API int32_t gridlight_rig_create_default(gridlight_rig** out_rig);
GRIDLIGHT_API int32_t gridlight_rig_create(const gridlight_intrinsics* camera, const gridlight_intrinsics* projector,
                                           const gridlight_pose* prj_from_cam, gridlight_rig** out_rig);
GRIDLIGHT_API void gridlight_rig_destroy(gridlight_rig* rig);
GRIDLIGHT_API int32_t gridlight_rig_get(const gridlight_rig* rig, gridlight_intrinsics* camera,
                                        gridlight_intrinsics* projector, gridlight_pose* prj_from_cam);
/* Writes the rig in Gridlight's own format. */
GRIDLIGHT_API int32_t gridlight_rig_save(const gridlight_rig* rig, const char* path);

/* ---- Pattern ---------------------------------------------------------------------------- */

typedef struct gridlight_pattern_options {
  uint32_t struct_size;
  int32_t canvas_width;  /* 0: dense pattern on the projector image; else the canvas (cropped) */
  int32_t canvas_height;
  float brightness;      /* 0: default 1.0 */
} gridlight_pattern_options;
#define GRIDLIGHT_PATTERN_OPTIONS_INIT {sizeof(gridlight_pattern_options), 0, 0, 1.0f}

/* Renders the colour-grid pattern for the rig's projector as BGR8 into `bgr`, rows of
 * `stride_bytes`. With bgr == NULL only reports the size. A buffer that is too small gives
 * GRIDLIGHT_ERROR_BUFFER_TOO_SMALL with the size still reported. */
GRIDLIGHT_API int32_t gridlight_pattern_render(const gridlight_rig* rig, const gridlight_pattern_options* options,
                                               uint8_t* bgr, size_t buffer_bytes, int32_t stride_bytes,
                                               int32_t* out_width, int32_t* out_height);


/* ---- Session: scan once, then track every frame ----------------------------------------- */

typedef struct gridlight_session gridlight_session;
typedef struct gridlight_scan gridlight_scan;

typedef struct gridlight_session_options {
  uint32_t struct_size;
  int32_t canvas_width;   /* pattern variant, as in gridlight_pattern_options (0: dense) */
  int32_t canvas_height;
  int32_t max_keypoints;  /* per tracked frame; 0: the SDK's default */
  float ratio_test;       /* 2-NN ratio; 0: the default 0.7 */
  int32_t use_klt;        /* frame-to-frame KLT between detections: -1 default, 0 off, 1 on */
  /* Added in 0.2 (older structs stop before it and get the default): smoothing of detection poses
   * with at most one frame of lag (less jitter, see docs/tracking.md): -1 default (off), 0 off, 1 on. */
  int32_t smooth_pose;
  /* Added in 0.3: map growth, points triangulated from well-posed keyframes added to the working
   * map so tracking goes on where the scan did not reach (see docs/tracking.md; not saved with
   * the map): -1 default (off), 0 off, 1 on. */
  int32_t grow_map;
} gridlight_session_options;
#define GRIDLIGHT_SESSION_OPTIONS_INIT {sizeof(gridlight_session_options), 0, 0, 0, 0.0f, -1, -1, -1}

GRIDLIGHT_API int32_t gridlight_session_create(const gridlight_rig* rig, const gridlight_session_options* options,
                                               gridlight_session** out_session);
GRIDLIGHT_API void gridlight_session_destroy(gridlight_session* session);

/* Return non-zero to cancel the call in progress (it then returns GRIDLIGHT_ERROR_CANCELLED and
 * leaves the session as it was before the call). */
typedef int32_t (*gridlight_progress_callback)(float fraction, const char* stage, void* user_data);

typedef struct gridlight_scan_options {
  uint32_t struct_size;
  gridlight_progress_callback progress; /* may be NULL */
  void* user_data;
} gridlight_scan_options;
#define GRIDLIGHT_SCAN_OPTIONS_INIT {sizeof(gridlight_scan_options), NULL, NULL}

/* Scans the pattern frame, builds the tracking map from the scan and the reference frame (same
 * pose, pattern off) and resets tracking. `out_scan` (may be NULL) receives the scan, owned by
 * the caller. On failure the session keeps its previous map. */
GRIDLIGHT_API int32_t gridlight_session_scan(gridlight_session* session, const gridlight_image_view* pattern_frame,
                                             const gridlight_image_view* reference_frame,
                                             const gridlight_scan_options* options, gridlight_scan** out_scan);

/* Counts of a scan. An output struct: set struct_size (GRIDLIGHT_SCAN_INFO_INIT); the library
 * fills the fields that fit. */
typedef struct gridlight_scan_info {
  uint32_t struct_size;
  int32_t candidates;   /* grid node candidates (stripe crossings) */
  int32_t decoded;      /* nodes with a (col, row) label */
  int32_t amended;      /* decoded nodes whose colour the code corrected */
  int32_t rejected;     /* labelled candidates dropped */
  int32_t triangulated; /* nodes with a 3D point */
  int32_t triangles;    /* surface mesh triangles */
  int32_t map_points;   /* keypoints of the reference frame anchored on the surface */
  double milliseconds;  /* scan and map building */
} gridlight_scan_info;
#define GRIDLIGHT_SCAN_INFO_INIT {sizeof(gridlight_scan_info), 0, 0, 0, 0, 0, 0, 0, 0.0}

GRIDLIGHT_API int32_t gridlight_scan_get_info(const gridlight_scan* scan, gridlight_scan_info* out_info);
#define GRIDLIGHT_PLY_POINTS 1 /* triangulated nodes as a point cloud */
#define GRIDLIGHT_PLY_MESH 2   /* the surface mesh */
GRIDLIGHT_API int32_t gridlight_scan_export_ply(const gridlight_scan* scan, const char* path, int32_t what);
GRIDLIGHT_API void gridlight_scan_destroy(gridlight_scan* scan);

/* Maps: save the session's map, or track against one saved earlier (same camera). */
GRIDLIGHT_API int32_t gridlight_session_save_map(const gridlight_session* session, const char* path);
/* Added in 0.4: saves the map frames are matched against, the scan's points and those grown
 * from keyframes so far (grow_map), in the same format; gridlight_session_load_map reads it. */
GRIDLIGHT_API int32_t gridlight_session_save_working_map(const gridlight_session* session, const char* path);
GRIDLIGHT_API int32_t gridlight_session_load_map(gridlight_session* session, const char* path);

#define GRIDLIGHT_TRACKING_INITIALIZING 0
#define GRIDLIGHT_TRACKING_TRACKING 1
#define GRIDLIGHT_TRACKING_LIMITED 2
#define GRIDLIGHT_TRACKING_LOST 3

#define GRIDLIGHT_REASON_NONE 0
#define GRIDLIGHT_REASON_TOO_DARK 1
#define GRIDLIGHT_REASON_TOO_BLURRED 2
#define GRIDLIGHT_REASON_TOO_FEW_FEATURES 3
#define GRIDLIGHT_REASON_TOO_FEW_MATCHES 4
#define GRIDLIGHT_REASON_TOO_FEW_INLIERS 5
#define GRIDLIGHT_REASON_LOW_INLIER_RATIO 6
#define GRIDLIGHT_REASON_HIGH_REPROJECTION_ERROR 7
#define GRIDLIGHT_REASON_IMPLAUSIBLE_POSE 8
#define GRIDLIGHT_REASON_FEW_INLIERS 9
#define GRIDLIGHT_REASON_AMBIGUOUS_POSE 10 /* two poses explain the matches about equally well */

/* One tracked frame. An output struct: set struct_size (GRIDLIGHT_FRAME_RESULT_INIT). */
typedef struct gridlight_frame_result {
  uint32_t struct_size;
  int32_t state;    /* GRIDLIGHT_TRACKING_* */
  int32_t reason;   /* GRIDLIGHT_REASON_* */
  int32_t has_pose; /* 1 for TRACKING and LIMITED; cam_from_world is zero otherwise */
  int32_t keypoints;
  int32_t matches;
  int32_t inliers;
  int32_t reserved; /* 0 */
  double rms_px;
  gridlight_pose cam_from_world;
  double timestamp;    /* the frame's */
  double milliseconds; /* the whole track call */
  /* Added in 0.4 (a 0.1-0.3 struct, 152 bytes, gets the fields above): where the pose comes from
   * and what the tracker did for it (docs/tracking.md). */
  int32_t pose_source;        /* GRIDLIGHT_POSE_SOURCE_* */
  int32_t seed;               /* detections: GRIDLIGHT_SEED_* the pose stands on */
  int32_t guided_matches;     /* matches of the last guided round after a detected pose (0: none) */
  int32_t clusters_tried;     /* seeds from clustered candidates tried (0: that step did not run) */
  int32_t grown_points;       /* map points this frame added (grow_map; 0 unless it became a keyframe) */
  int32_t map_points;         /* points frames are matched against: the scan's and those grown so far */
  double rotation_sigma_deg;  /* predicted uncertainty of the pose (0 without one) */
  double position_sigma_percent; /* of the camera-scene distance */
} gridlight_frame_result;
#define GRIDLIGHT_FRAME_RESULT_INIT \
  {sizeof(gridlight_frame_result), 0, 0, 0, 0, 0, 0, 0, 0.0, {{0}, {0}}, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 0.0, 0.0}

#define GRIDLIGHT_POSE_SOURCE_NONE 0
#define GRIDLIGHT_POSE_SOURCE_DETECTION 1 /* SURF matched to the map */
#define GRIDLIGHT_POSE_SOURCE_KLT 2       /* points followed from the previous frame */

#define GRIDLIGHT_SEED_RATIO_TEST 0 /* RANSAC on the ratio-test matches (or no detected pose) */
#define GRIDLIGHT_SEED_WEAK 1       /* grown by guided matching from a weak RANSAC seed */
#define GRIDLIGHT_SEED_CLUSTER 2    /* a seed from clustered candidates, grown by guided matching */

/* Tracks one frame (the rig camera's size; any GRIDLIGHT_PIXEL_* format). A frame whose pose
 * cannot be trusted is not an error: the result says LOST and why. */
GRIDLIGHT_API int32_t gridlight_session_track(gridlight_session* session, const gridlight_image_view* frame,
                                              gridlight_frame_result* out_result);
/* Back to INITIALIZING against the same map. */
GRIDLIGHT_API int32_t gridlight_session_reset(gridlight_session* session);
GRIDLIGHT_API const char* gridlight_tracking_state_string(int32_t state);
GRIDLIGHT_API const char* gridlight_tracking_reason_string(int32_t reason);


/* ---- Virtual rig: frames with no hardware (for samples, tests and app development) -------- */

typedef struct gridlight_virtual_rig gridlight_virtual_rig;

typedef struct gridlight_virtual_rig_options {
  uint32_t struct_size;
  const char* scene_path; /* scene YAML (see docs); NULL: the embedded default scene */
  const char* data_dir;   /* folder the scene's meshes and textures are relative to; NULL: built-in */
  int32_t supersampling;  /* samples per pixel along each axis; 0: 2 */
  float read_noise;       /* 8-bit levels; negative: the default (1.5) */
  uint64_t seed;          /* noise seed; 0: 1 */
} gridlight_virtual_rig_options;
#define GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT {sizeof(gridlight_virtual_rig_options), NULL, NULL, 0, -1.0f, 0}

GRIDLIGHT_API int32_t gridlight_virtual_rig_create(const gridlight_rig* rig, const gridlight_virtual_rig_options* options,
                                                   gridlight_virtual_rig** out_virtual_rig);
GRIDLIGHT_API void gridlight_virtual_rig_destroy(gridlight_virtual_rig* virtual_rig);

#define GRIDLIGHT_PROJECT_NOTHING 0 /* projector off: ambient light only */
#define GRIDLIGHT_PROJECT_WHITE 1
#define GRIDLIGHT_PROJECT_PATTERN 2 /* the colour grid (dense variant) */

/* Renders the camera frame at `cam_from_world` (NULL: the scan-time pose, identity) with the
 * projector showing `what`, as BGR8 into `bgr` (camera size, rows of `stride_bytes`). The
 * projector stays where the rig put it at scan time. `frame_index` picks the noise. */
GRIDLIGHT_API int32_t gridlight_virtual_rig_render(gridlight_virtual_rig* virtual_rig, int32_t what,
                                                   const gridlight_pose* cam_from_world, uint64_t frame_index,
                                                   uint8_t* bgr, size_t buffer_bytes, int32_t stride_bytes);

/* Writes an image view to a file (PNG, JPEG, ... by extension). */
GRIDLIGHT_API int32_t gridlight_image_write(const gridlight_image_view* image, const char* path);


/* ---- Renderer: virtual content over camera frames, offscreen OpenGL ---------------------- */

typedef struct gridlight_renderer gridlight_renderer;

#define GRIDLIGHT_GL_AUTO 0   /* EGL (surfaceless, then device), then OSMesa */
#define GRIDLIGHT_GL_EGL 1
#define GRIDLIGHT_GL_OSMESA 2

#define GRIDLIGHT_DISTORTION_UNDISTORT_BACKGROUND 0 /* output is the ideal pinhole image */
#define GRIDLIGHT_DISTORTION_DISTORT_CONTENT 1      /* output matches the raw camera frame */
#define GRIDLIGHT_DISTORTION_IGNORE 2

typedef struct gridlight_renderer_options {
  uint32_t struct_size;
  int32_t width;        /* output size; 0: 640x480 */
  int32_t height;
  int32_t msaa_samples; /* -1: default (4); 0 or 1: off */
  int32_t backend;      /* GRIDLIGHT_GL_* */
  int32_t distortion;   /* GRIDLIGHT_DISTORTION_* */
  double near_plane;    /* scene units; 0: the default (1) */
  double far_plane;     /* 0: the default (10000) */
} gridlight_renderer_options;
#define GRIDLIGHT_RENDERER_OPTIONS_INIT {sizeof(gridlight_renderer_options), 0, 0, -1, GRIDLIGHT_GL_AUTO, \
                                         GRIDLIGHT_DISTORTION_UNDISTORT_BACKGROUND, 0.0, 0.0}

/* Opens an OpenGL 3.3 core context with no display. Fails with GRIDLIGHT_ERROR_INVALID_STATE
 * naming every backend tried when none works. */
GRIDLIGHT_API int32_t gridlight_renderer_create(const gridlight_renderer_options* options, gridlight_renderer** out_renderer);
GRIDLIGHT_API void gridlight_renderer_destroy(gridlight_renderer* renderer);

#define GRIDLIGHT_SHAPE_AXES 1 /* x red, y green, z blue, `size` long */
#define GRIDLIGHT_SHAPE_CUBE 2 /* `size` wide, centred on the model origin */
#define GRIDLIGHT_SHAPE_GRID 3 /* `size` square on the model's z = 0 plane */

/* Adds content; `world_from_model` is a row-major 4x4 affine matrix (NULL: identity). */
GRIDLIGHT_API int32_t gridlight_renderer_add_model(gridlight_renderer* renderer, const char* path,
                                                   const double world_from_model[16], int32_t* out_object_id);
GRIDLIGHT_API int32_t gridlight_renderer_add_shape(gridlight_renderer* renderer, int32_t shape, double size,
                                                   const double world_from_model[16], int32_t* out_object_id);
GRIDLIGHT_API int32_t gridlight_renderer_set_transform(gridlight_renderer* renderer, int32_t object_id,
                                                       const double world_from_model[16]);
/* Hides content behind the scanned surface (NULL: no occluder). */
GRIDLIGHT_API int32_t gridlight_renderer_set_occluder(gridlight_renderer* renderer, const gridlight_scan* scan);

/* Draws the camera frame `background` (NULL: clear colour) seen by `camera` at `cam_from_world`
 * with the content over it, and reads the result into `out` (renderer size, rows top-down,
 * `out_stride_bytes` apart, `out_format` GRIDLIGHT_PIXEL_RGBA8, RGB8 or BGR8). */
GRIDLIGHT_API int32_t gridlight_renderer_render(gridlight_renderer* renderer, const gridlight_intrinsics* camera,
                                                const gridlight_pose* cam_from_world,
                                                const gridlight_image_view* background, uint8_t* out,
                                                size_t out_bytes, int32_t out_stride_bytes, int32_t out_format);

/* ---- Frame sources: cameras, image folders, videos, the virtual rig, recordings ----------- */

/* The application pulls frames: gridlight_source_read() returns the next one, and nothing runs in
 * the background. A source is opened and started by its gridlight_source_open_* call. */
typedef struct gridlight_source gridlight_source;

#define GRIDLIGHT_SOURCE_V4L2 1         /* a V4L2 camera node (/dev/videoN) */
#define GRIDLIGHT_SOURCE_IMAGE_FOLDER 2 /* images sorted by file name */
#define GRIDLIGHT_SOURCE_VIDEO_FILE 3   /* decoded with FFmpeg */
#define GRIDLIGHT_SOURCE_VIRTUAL_RIG 4  /* rendered by the virtual rig along a trajectory */
#define GRIDLIGHT_SOURCE_REPLAY 5       /* a recording made with gridlight_recorder */

#define GRIDLIGHT_V4L2_FORMAT_ANY 0   /* YUYV when it reaches the requested rate at that size, else MJPEG */
#define GRIDLIGHT_V4L2_FORMAT_YUYV 1
#define GRIDLIGHT_V4L2_FORMAT_MJPEG 2

#define GRIDLIGHT_PACING_AS_FAST_AS_POSSIBLE 0 /* finite sources: the next frame at once */
#define GRIDLIGHT_PACING_RECORDED 1            /* finite sources: each frame when its time stamp is due */

typedef struct gridlight_camera_options {
  uint32_t struct_size;
  const char* device;   /* NULL: "/dev/video0" */
  int32_t width;        /* exactly this size (the rig calibration's); 0: 640x480 */
  int32_t height;
  double fps;           /* the nearest rate the camera has at that size; 0: 30 */
  int32_t pixel_format; /* GRIDLIGHT_V4L2_FORMAT_* */
  int32_t buffer_count; /* driver buffers to map; 0: 4 */
  double exposure_ms;   /* manual exposure (the thesis used 15); 0: leave the camera's own */
  int32_t gain;         /* V4L2 gain in the device's units; -1: leave the camera's own */
  int32_t require_controls; /* 1: fail when exposure or gain cannot be set; 0: a log note */
} gridlight_camera_options;
#define GRIDLIGHT_CAMERA_OPTIONS_INIT {sizeof(gridlight_camera_options), NULL, 0, 0, 0.0, GRIDLIGHT_V4L2_FORMAT_ANY, 0, 0.0, -1, 0}

/* Opens a V4L2 camera and starts streaming. A path that does not exist or is no camera gives
 * GRIDLIGHT_ERROR_FILE; a size or format the camera lacks GRIDLIGHT_ERROR_INVALID_ARGUMENT with
 * the modes it has. */
GRIDLIGHT_API int32_t gridlight_source_open_camera(const gridlight_camera_options* options, gridlight_source** out_source);

typedef struct gridlight_file_source_options {
  uint32_t struct_size;
  int32_t kind;   /* 0: from the path (a folder with manifest.yml is a recording, another folder
                     an image folder, a file a video); or GRIDLIGHT_SOURCE_IMAGE_FOLDER,
                     _VIDEO_FILE or _REPLAY */
  int32_t pacing; /* GRIDLIGHT_PACING_* */
  double fps;     /* image folders: their rate (0: 30); videos: overrides the file's (0: the file's) */
} gridlight_file_source_options;
#define GRIDLIGHT_FILE_SOURCE_OPTIONS_INIT {sizeof(gridlight_file_source_options), 0, GRIDLIGHT_PACING_AS_FAST_AS_POSSIBLE, 0.0}

/* Opens an image folder, a video file or a recording and starts it. A missing, empty or corrupt
 * one gives GRIDLIGHT_ERROR_FILE naming the file (and the key, for recordings). */
GRIDLIGHT_API int32_t gridlight_source_open_file(const char* path, const gridlight_file_source_options* options,
                                                 gridlight_source** out_source);

typedef struct gridlight_virtual_rig_source_options {
  uint32_t struct_size;
  const gridlight_virtual_rig_options* virtual_rig; /* NULL: defaults */
  int32_t pacing;         /* GRIDLIGHT_PACING_* */
  int32_t scan_frames;    /* frames at the scan-time pose before the orbit starts (an app grabs
                             its pattern and reference frames there, as with a camera held
                             still); -1: 2 */
  int32_t frames;         /* orbit frames after those; 0: 30 */
  double fps;             /* 0: 30 */
  double yaw_amplitude_deg;   /* one sine period of yaw over the orbit; < 0: 9.74 (0.17 rad) */
  double pitch_amplitude_deg; /* half a period of pitch; < 0: 5.16 (0.09 rad) */
  double distance_min;    /* the distance, as a factor of the scan-time one, swept min -> max ->
                             min; 0: 1 */
  double distance_max;
  const gridlight_pose* poses; /* instead of the orbit: `pose_count` cam_from_world poses, one per
                                  frame at `fps` (NULL: the orbit) */
  int32_t pose_count;
  int32_t projector;      /* what the projector shows at first: GRIDLIGHT_PROJECT_* */
} gridlight_virtual_rig_source_options;
#define GRIDLIGHT_VIRTUAL_RIG_SOURCE_OPTIONS_INIT {sizeof(gridlight_virtual_rig_source_options), NULL, \
    GRIDLIGHT_PACING_AS_FAST_AS_POSSIBLE, -1, 0, 0.0, -1.0, -1.0, 0.0, 0.0, NULL, 0, GRIDLIGHT_PROJECT_WHITE}

/* The virtual rig of `rig` as a source: every frame carries its ground-truth pose in
 * gridlight_frame_info. The orbit turns about the centre of what the camera sees at scan time. */
GRIDLIGHT_API int32_t gridlight_source_open_virtual_rig(const gridlight_rig* rig,
                                                        const gridlight_virtual_rig_source_options* options,
                                                        gridlight_source** out_source);
/* What a virtual rig's projector shows from the next frame on (GRIDLIGHT_PROJECT_*): how an app
 * "projects" its pattern. GRIDLIGHT_ERROR_INVALID_STATE for other sources. */
GRIDLIGHT_API int32_t gridlight_source_set_projector(gridlight_source* source, int32_t what);

GRIDLIGHT_API void gridlight_source_destroy(gridlight_source* source);

/* One frame's details. An output struct: set struct_size (GRIDLIGHT_FRAME_INFO_INIT). */
typedef struct gridlight_frame_info {
  uint32_t struct_size;
  int32_t has_pose;  /* 1 when the source knows the pose: the virtual rig's ground truth, or the
                        pose a recording stored */
  uint64_t sequence; /* cameras: the driver's counter (a gap = dropped frames); else the index */
  double timestamp;  /* seconds; cameras: the driver's, CLOCK_MONOTONIC */
  gridlight_pose cam_from_world;
} gridlight_frame_info;
#define GRIDLIGHT_FRAME_INFO_INIT {sizeof(gridlight_frame_info), 0, 0, 0.0, {{0}, {0}}}

/* Waits at most `timeout_ms` (negative: no limit) for the next frame and points `out_frame` at it:
 * BGR8, owned by the source, valid until the next read, reopen or destroy. `out_info` may be NULL.
 * GRIDLIGHT_ERROR_TIMEOUT, _END_OF_STREAM and _DEVICE_LOST say why there is no frame (then
 * out_frame's data is NULL); after DEVICE_LOST, gridlight_source_reopen() once it is back. */
GRIDLIGHT_API int32_t gridlight_source_read(gridlight_source* source, int32_t timeout_ms, gridlight_image_view* out_frame,
                                            gridlight_frame_info* out_info);
/* Closes and opens the source again: a camera reconnects, a finite source starts over. */
GRIDLIGHT_API int32_t gridlight_source_reopen(gridlight_source* source);

/* A source's properties. An output struct: set struct_size (GRIDLIGHT_SOURCE_INFO_INIT). */
typedef struct gridlight_source_info {
  uint32_t struct_size;
  int32_t kind;          /* GRIDLIGHT_SOURCE_* */
  int32_t width;
  int32_t height;
  int32_t pixel_format;  /* of the frames read: GRIDLIGHT_PIXEL_BGR8 */
  int32_t reserved;      /* 0 */
  double fps;            /* nominal; 0 when unknown */
  int64_t frame_count;   /* frames of a finite source; -1 for cameras or when unknown */
  const char* description; /* "v4l2 /dev/video0 (HD Webcam) 640x480 MJPG 30 fps"; owned by the
                              source, valid until the next call on it */
} gridlight_source_info;
#define GRIDLIGHT_SOURCE_INFO_INIT {sizeof(gridlight_source_info), 0, 0, 0, 0, 0, 0.0, 0, NULL}

/* Fails with GRIDLIGHT_ERROR_INVALID_STATE while the source is closed (after DEVICE_LOST). */
GRIDLIGHT_API int32_t gridlight_source_get_info(gridlight_source* source, gridlight_source_info* out_info);
/* The rig a recording was made with, as a new handle (GRIDLIGHT_ERROR_INVALID_STATE for other
 * sources and for recordings without one). */
GRIDLIGHT_API int32_t gridlight_source_get_rig(const gridlight_source* source, gridlight_rig** out_rig);

/* ---- Recording a session to a folder (replayed by gridlight_source_open_file) -------------- */

/* The folder holds manifest.yml (format gridlight-recording, with its version), frames/NNNNNN.png
 * (lossless), timestamps.csv, poses.csv (the frames' own poses), rig.yml, pattern.yml and
 * tracking.csv (the tracking results given to gridlight_recorder_write); numbers with 17
 * significant digits, so a replay gives the same doubles. Rows are flushed frame by frame: a
 * session cut short still replays up to its last whole frame. */
typedef struct gridlight_recorder gridlight_recorder;

typedef struct gridlight_recorder_options {
  uint32_t struct_size;
  const char* folder;             /* created; must be missing or empty unless `overwrite` */
  const char* source_description; /* for people, into the manifest; NULL: "" */
  int32_t overwrite;              /* 1: replace a recording there (only a recording's files) */
  int32_t png_compression;        /* 0..9; -1: 1 (fast: it runs at camera rate) */
  const gridlight_rig* rig;       /* saved as rig.yml; NULL: none */
  const char* pattern_descriptor; /* a pattern .yml to copy as pattern.yml; NULL: none */
} gridlight_recorder_options;
#define GRIDLIGHT_RECORDER_OPTIONS_INIT {sizeof(gridlight_recorder_options), NULL, NULL, 0, -1, NULL, NULL}

GRIDLIGHT_API int32_t gridlight_recorder_create(const gridlight_recorder_options* options, gridlight_recorder** out_recorder);
/* Appends a frame (any GRIDLIGHT_PIXEL_* format, stored as BGR8; every frame the size of the
 * first). `info` (may be NULL: sequence = index, the view's timestamp, no pose) gives its sequence,
 * time stamp and own pose; `result` (may be NULL) the tracking result, written to tracking.csv. */
GRIDLIGHT_API int32_t gridlight_recorder_write(gridlight_recorder* recorder, const gridlight_image_view* frame,
                                               const gridlight_frame_info* info, const gridlight_frame_result* result);
/* Writes the final manifest (complete: 1); later writes fail with GRIDLIGHT_ERROR_INVALID_STATE.
 * destroy() finishes a recording that was not. */
GRIDLIGHT_API int32_t gridlight_recorder_finish(gridlight_recorder* recorder);
GRIDLIGHT_API void gridlight_recorder_destroy(gridlight_recorder* recorder);

/* ---- Frame sequences to a video file ------------------------------------------------------ */

/* Motion-JPEG AVI through OpenCV's own writer (no system codec needed), for overlays and demos. */
typedef struct gridlight_video_writer gridlight_video_writer;

/* Opens `path` for frames of width x height (1..16384 each) at `fps` (0 < fps <= 1000).
 * GRIDLIGHT_ERROR_FILE when the file cannot be written. */
GRIDLIGHT_API int32_t gridlight_video_writer_create(const char* path, int32_t width, int32_t height, double fps,
                                                    gridlight_video_writer** out_writer);
/* Appends one frame of the writer's size (any GRIDLIGHT_PIXEL_* format, converted to BGR). */
GRIDLIGHT_API int32_t gridlight_video_writer_write(gridlight_video_writer* writer, const gridlight_image_view* frame);
/* Closes the file; later writes fail with GRIDLIGHT_ERROR_INVALID_STATE. destroy() closes a
 * writer that was not finished. */
GRIDLIGHT_API int32_t gridlight_video_writer_finish(gridlight_video_writer* writer);
GRIDLIGHT_API void gridlight_video_writer_destroy(gridlight_video_writer* writer);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* GRIDLIGHT_GRIDLIGHT_H_ */
