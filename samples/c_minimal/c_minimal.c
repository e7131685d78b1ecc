/*
 * c_minimal: the Gridlight flow in pure C99 against the installed libgridlight.
 *
 * Scans the virtual rig's default scene (pattern frame + white-light reference frame), then tracks
 * a short camera orbit and prints one line per frame: state, inliers and the cam_from_world pose.
 * Each tracked frame gets a virtual cube and axes drawn over it with the tracked pose, hidden
 * behind the scanned surface; frames and overlays are written as PNGs to the output folder.
 *
 *   cc -std=c99 c_minimal.c $(pkg-config --cflags --libs gridlight) -lm -o c_minimal
 *   ./c_minimal OUT_DIR [FRAMES]
 */
#include <gridlight/gridlight.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int check(int32_t status, const char* what) {
  if (status != GRIDLIGHT_OK) {
    fprintf(stderr, "c_minimal: %s failed: %s: %s\n", what, gridlight_status_string(status), gridlight_last_error_message());
    return 0;
  }
  return 1;
}

/* A camera turned by `yaw` about the vertical axis through a point `depth` ahead of it. */
static gridlight_pose orbit(double yaw, double depth) {
  gridlight_pose p;
  const double c = cos(yaw), s = sin(yaw);
  /* world_R_cam = Ry(yaw); cam_from_world.R = Ry^T; centre = target + Ry * (-target). */
  const double cx = -s * depth, cz = depth - c * depth;
  double R[9] = {c, 0, -s, 0, 1, 0, s, 0, c};
  int i;
  for (i = 0; i < 9; ++i) p.rotation[i] = R[i];
  p.translation[0] = -(R[0] * cx + R[2] * cz);
  p.translation[1] = 0.0;
  p.translation[2] = -(R[6] * cx + R[8] * cz);
  return p;
}

int main(int argc, char** argv) {
  const char* out = argc > 1 ? argv[1] : ".";
  const int frames = argc > 2 ? atoi(argv[2]) : 5;
  gridlight_rig* rig = NULL;
  gridlight_virtual_rig* vr = NULL;
  gridlight_session* session = NULL;
  gridlight_scan* scan = NULL;
  gridlight_renderer* renderer = NULL;
  gridlight_renderer_options renderer_options = GRIDLIGHT_RENDERER_OPTIONS_INIT;
  /* A 60 mm cube floating before the scene, and axes at the world origin's depth. */
  const double world_from_cube[16] = {1, 0, 0, 30, 0, 1, 0, 40, 0, 0, 1, 930, 0, 0, 0, 1};
  const double world_from_axes[16] = {1, 0, 0, -60, 0, 1, 0, 0, 0, 0, 1, 1000, 0, 0, 0, 1};
  unsigned char* overlay = NULL;
  gridlight_intrinsics cam;
  gridlight_virtual_rig_options vr_options = GRIDLIGHT_VIRTUAL_RIG_OPTIONS_INIT;
  gridlight_scan_info info = GRIDLIGHT_SCAN_INFO_INIT;
  unsigned char *pattern = NULL, *reference = NULL, *frame = NULL;
  gridlight_image_view pattern_view, reference_view, frame_view;
  size_t bytes;
  int32_t stride;
  char path[1024];
  int ok = 0, i;

  printf("libgridlight %s (header %d)\n", gridlight_runtime_version_string(), GRIDLIGHT_HEADER_VERSION);
  if (!check(gridlight_rig_create_default(&rig), "gridlight_rig_create_default")) goto done;
  if (!check(gridlight_rig_get(rig, &cam, NULL, NULL), "gridlight_rig_get")) goto done;
  if (!check(gridlight_virtual_rig_create(rig, &vr_options, &vr), "gridlight_virtual_rig_create")) goto done;
  stride = cam.width * 3;
  bytes = (size_t)stride * (size_t)cam.height;
  pattern = malloc(bytes);
  reference = malloc(bytes);
  frame = malloc(bytes);
  overlay = malloc(bytes);
  if (!pattern || !reference || !frame || !overlay) goto done;
  if (!check(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_PATTERN, NULL, 0, pattern, bytes, stride), "render pattern frame")) goto done;
  if (!check(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, NULL, 1, reference, bytes, stride), "render reference frame")) goto done;
  pattern_view.data = pattern;
  pattern_view.width = cam.width;
  pattern_view.height = cam.height;
  pattern_view.stride_bytes = stride;
  pattern_view.pixel_format = GRIDLIGHT_PIXEL_BGR8;
  pattern_view.timestamp = 0.0;
  reference_view = pattern_view;
  reference_view.data = reference;
  frame_view = pattern_view;
  frame_view.data = frame;
  snprintf(path, sizeof(path), "%s/scan_frame.png", out);
  if (!check(gridlight_image_write(&pattern_view, path), "write scan frame")) goto done;

  if (!check(gridlight_session_create(rig, NULL, &session), "gridlight_session_create")) goto done;
  if (!check(gridlight_session_scan(session, &pattern_view, &reference_view, NULL, &scan), "gridlight_session_scan")) goto done;
  if (!check(gridlight_scan_get_info(scan, &info), "gridlight_scan_get_info")) goto done;
  printf("scan: %d nodes decoded, %d triangulated, %d map points, %.1f ms\n", info.decoded, info.triangulated,
         info.map_points, info.milliseconds);

  renderer_options.width = cam.width;
  renderer_options.height = cam.height;
  if (!check(gridlight_renderer_create(&renderer_options, &renderer), "gridlight_renderer_create")) goto done;
  if (!check(gridlight_renderer_add_shape(renderer, GRIDLIGHT_SHAPE_CUBE, 60.0, world_from_cube, NULL), "add cube")) goto done;
  if (!check(gridlight_renderer_add_shape(renderer, GRIDLIGHT_SHAPE_AXES, 80.0, world_from_axes, NULL), "add axes")) goto done;
  if (!check(gridlight_renderer_set_occluder(renderer, scan), "gridlight_renderer_set_occluder")) goto done;

  printf("frame,state,inliers,rx_deg_yaw_truth,r0,r1,r2,r3,r4,r5,r6,r7,r8,tx,ty,tz\n");
  for (i = 0; i < frames; ++i) {
    const double yaw = 0.05 * sin(6.2831853 * i / (frames > 1 ? frames - 1 : 1));
    const gridlight_pose truth = orbit(yaw, 1050.0);
    gridlight_frame_result r = GRIDLIGHT_FRAME_RESULT_INIT;
    int k;
    if (!check(gridlight_virtual_rig_render(vr, GRIDLIGHT_PROJECT_WHITE, &truth, (uint64_t)(10 + i), frame, bytes, stride), "render frame")) goto done;
    frame_view.timestamp = i / 30.0;
    if (!check(gridlight_session_track(session, &frame_view, &r), "gridlight_session_track")) goto done;
    printf("%d,%s,%d,%.3f", i, gridlight_tracking_state_string(r.state), r.inliers, yaw * 57.29578);
    for (k = 0; k < 9; ++k) printf(",%.17g", r.cam_from_world.rotation[k]);
    for (k = 0; k < 3; ++k) printf(",%.17g", r.cam_from_world.translation[k]);
    printf("\n");
    snprintf(path, sizeof(path), "%s/frame_%04d.png", out, i);
    if (!check(gridlight_image_write(&frame_view, path), "write frame")) goto done;
    if (r.has_pose) {
      gridlight_image_view overlay_view = frame_view;
      overlay_view.data = overlay;
      if (!check(gridlight_renderer_render(renderer, &cam, &r.cam_from_world, &frame_view, overlay, bytes, stride,
                                           GRIDLIGHT_PIXEL_BGR8), "gridlight_renderer_render")) goto done;
      snprintf(path, sizeof(path), "%s/overlay_%04d.png", out, i);
      if (!check(gridlight_image_write(&overlay_view, path), "write overlay")) goto done;
    }
  }
  ok = 1;

done:
  gridlight_renderer_destroy(renderer);
  gridlight_scan_destroy(scan);
  gridlight_session_destroy(session);
  gridlight_virtual_rig_destroy(vr);
  gridlight_rig_destroy(rig);
  free(pattern);
  free(reference);
  free(frame);
  free(overlay);
  return ok ? 0 : 1;
}
