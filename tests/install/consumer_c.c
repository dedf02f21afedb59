/* A C consumer of comac::capi (find_package(comac COMPONENTS capi)), and the C API example a
 * device build runs (target capi_example): loads the committed source checkpoint given as
 * argv[1], pushes a hand-made frame (a pinhole camera looking along the LiDAR's x axis, points
 * around the sensor, some out of view), steps `frames` times (argv[2], default 2) with `points`
 * points (argv[3], default 2000, at most MAX_N) and checks the labels and probabilities, and
 * that a misuse is an error code with a message; then three frames in the asynchronous mode,
 * unless argv[4] is "sync" (the adapter alone: what scripts/footprints.sh measures the resident
 * memory of; the asynchronous mode holds three predicting copies of the method besides).
 * Exit 0 when every check holds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "comac/capi/comac.h"

#define H 151
#define W 240
#define MAX_N 20000

static int failures = 0;

static void check(int ok, const char* what) {
  printf("%s: %s\n", ok ? "ok" : "FAILED", what);
  if (!ok) failures++;
}

static unsigned long long rng_state = 12345;
static float uniform(float lo, float hi) { /* a 64-bit LCG: the same frame everywhere */
  rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
  return lo + (hi - lo) * (float)((rng_state >> 40) & 0xffffff) / 16777216.0f;
}

int main(int argc, char** argv) {
  static float points[MAX_N * 4], image[H * W * 3], probs[MAX_N * 11];
  static int32_t labels[MAX_N];
  const float P[12] = {120, 0, 120, 0, 0, 120, 75, 0, 0, 0, 1, 0};
  const float Tr[12] = {0, -1, 0, 0, 0, 0, -1, 0, 1, 0, 0, 0}; /* camera x = -y, y = -z, z = x */
  comac_adapter* a = NULL;
  char msg[32];
  int64_t i, in_view = 0, labelled = 0;
  int k, c, classes, rows_ok = 1, frames = 2, N = 2000, async = 1;

  if (argc < 2 || argc > 5 || (argc > 2 && (frames = atoi(argv[2])) < 1) ||
      (argc > 3 && ((N = atoi(argv[3])) < 200 || N > MAX_N)) || (argc > 4 && strcmp(argv[4], "sync") != 0)) {
    fprintf(stderr, "usage: consumer_c source.ckpt [frames >= 1 [points in 200..%d [sync]]]\n", MAX_N);
    return 2;
  }
  if (argc > 4) async = 0;
  for (i = 0; i < N; ++i) {
    points[4 * i] = uniform(-10, 30);
    points[4 * i + 1] = uniform(-15, 15);
    points[4 * i + 2] = uniform(-2, 2);
    points[4 * i + 3] = uniform(0, 1);
  }
  for (i = 0; i < H * W * 3; ++i) image[i] = uniform(0, 1);

  if (comac_adapter_create(argv[1], "comac", "comac.lr=1e-4", 1, &a) != COMAC_OK) {
    fprintf(stderr, "FAILED: comac_adapter_create: %s\n", comac_last_error(NULL));
    return 1;
  }
  classes = comac_adapter_num_classes(a);
  check(classes == 11, "the model predicts 11 classes");
  for (k = 0; k < frames; ++k) {
    check(comac_adapter_push_frame(a, points, N, 4, image, H, W, P, Tr) == COMAC_OK, "push_frame");
    check(comac_adapter_step(a) == COMAC_OK, "step");
  }
  check(comac_adapter_labels(a, COMAC_MODALITY_FUSED, labels, N) == COMAC_OK, "labels");
  check(comac_adapter_probabilities(a, COMAC_MODALITY_FUSED, probs, N, classes) == COMAC_OK, "probabilities");
  for (i = 0; i < N; ++i) {
    /* The documented rule for which points are in view: x > 0, projecting inside the image. */
    const double x = points[4 * i], u = (120.0 * x - 120.0 * points[4 * i + 1]) / x,
                 v = (75.0 * x - 120.0 * points[4 * i + 2]) / x;
    const int seen = x > 0 && u > 0 && u < W && v > 0 && v < H;
    double sum = 0;
    for (c = 0; c < classes; ++c) sum += probs[i * classes + c];
    in_view += seen;
    if (labels[i] != COMAC_LABEL_NONE) labelled++;
    if (seen ? !(labels[i] >= 0 && labels[i] < classes && fabs(sum - 1.0) < 1e-4)
             : !(labels[i] == COMAC_LABEL_NONE && sum == 0.0))
      rows_ok = 0;
  }
  printf("%lld of %d points in view\n", (long long)in_view, N);
  check(in_view > 100 && in_view < N, "some points in view, some not");
  check(labelled == in_view, "a label for every point in view");
  check(rows_ok, "in view: a class in range and a distribution; out of view: COMAC_LABEL_NONE and zeros");
  sprintf(msg, "n is %d", N - 1);
  check(comac_adapter_labels(a, COMAC_MODALITY_FUSED, labels, N - 1) == COMAC_ERROR_INVALID_ARGUMENT &&
            strstr(comac_last_error(a), msg) != NULL,
        "a wrong n is an invalid argument naming it");
  /* The asynchronous mode: predict at once, adapt on the adapter's own thread. */
  if (async) {
    check(comac_adapter_set_async(a, 1) == COMAC_OK, "set_async on");
    for (k = 0; k < 3; ++k) {
      check(comac_adapter_push_frame(a, points, N, 4, image, H, W, P, Tr) == COMAC_OK, "push_frame (async)");
      check(comac_adapter_step(a) == COMAC_OK, "step (async)");
    }
    check(comac_adapter_labels(a, COMAC_MODALITY_FUSED, labels, N) == COMAC_OK, "labels (async)");
    check(comac_adapter_set_async(a, 0) == COMAC_OK, "set_async off");
  }
  comac_adapter_destroy(a);
  printf("comac C API consumer: %d failure(s)\n", failures);
  return failures == 0 ? 0 : 1;
}
