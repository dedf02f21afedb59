/* comac.h: the C API for embedding comac's test-time adaptation in another program.
 *
 * Plain C (C89 with <stdint.h>): opaque handles, a status code from every function, a message
 * for every failure, no exception crosses it. Link comac::capi (find_package(comac COMPONENTS
 * capi)); it needs comac's core only (no Embree, no CHOLMOD).
 *
 * Use: create an adapter from a source checkpoint, then per sensor frame push the frame, step
 * (predict, then adapt on it) and read the labels or probabilities.
 *
 *   comac_adapter* a;
 *   if (comac_adapter_create("source.ckpt", "comac", NULL, 1, &a) != COMAC_OK) fail(comac_last_error(NULL));
 *   comac_adapter_push_frame(a, points, n, 4, rgb, h, w, P, Tr);
 *   comac_adapter_step(a);
 *   comac_adapter_labels(a, COMAC_MODALITY_FUSED, labels, n);
 *   comac_adapter_destroy(a);
 *
 * Which points get labels: those in the camera's view, the rule of comac's KITTI reader and
 * simulator: x > 0 in the LiDAR frame, in front of the camera, and projecting strictly inside
 * the image (0 < u < w, 0 < v < h). Every other input point gets COMAC_LABEL_NONE and a row of
 * zero probabilities. Results come back in the input order, one per input point.
 *
 * Adaptation is synchronous by default: comac_adapter_step runs the optimizer step on the
 * calling thread before it returns. comac_adapter_set_async(a, 1) moves it to a thread of the
 * adapter's own: comac_adapter_step then predicts at once and adapts in the background.
 *
 * Threads: one adapter is used by one thread at a time; different adapters are independent.
 */
#ifndef COMAC_CAPI_COMAC_H
#define COMAC_CAPI_COMAC_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct comac_adapter comac_adapter;

typedef enum comac_status {
  COMAC_OK = 0,
  COMAC_ERROR_INVALID_ARGUMENT = 1, /* a NULL pointer, a size that does not match, bad values or settings */
  COMAC_ERROR_IO = 2,               /* a file that cannot be read or written */
  COMAC_ERROR_STATE = 3,            /* called out of order: no frame pushed, no prediction made yet */
  COMAC_ERROR_INTERNAL = 4          /* anything else (out of memory, a bug): see the message */
} comac_status;

/* Which prediction to read: the cross-modal one (mean of the 2D and 3D probabilities, the 3D
 * alone for a frame without image), the camera network's or the LiDAR network's. Functions
 * take it as an int (one of these values; anything else is COMAC_ERROR_INVALID_ARGUMENT):
 * an out-of-range value in an enum parameter would be undefined behaviour in C++. */
typedef enum comac_modality {
  COMAC_MODALITY_FUSED = 0,
  COMAC_MODALITY_2D = 1,
  COMAC_MODALITY_3D = 2
} comac_modality;

/* The label of an input point outside the camera's view. */
#define COMAC_LABEL_NONE (-1)

/* The message of the last call on `a` that failed ("" when the last call succeeded), naming
 * the function, the argument and the problem; with a == NULL the same for the last call on this
 * thread without an adapter (comac_adapter_create, or one passed a NULL adapter). The string
 * lives until the next call on the same adapter (or thread). */
const char* comac_last_error(const comac_adapter* a);

/* Loads a source checkpoint (comac pretrain's source.ckpt) and builds the adaptation method
 * `method` ("comac", "tent", "source", ...; "lame" needs the full library) with the checkpoint
 * preset's settings, overridden by `settings` when not NULL: either "key=value,..." relative to
 * the preset's "adapt" object (e.g. "comac.lr=1e-4"), or a JSON object of the same shape
 * ({"comac": {"lr": 1e-4}}), merged over it. `seed` seeds the method's random choices. */
comac_status comac_adapter_create(const char* checkpoint_path, const char* method, const char* settings,
                                  uint64_t seed, comac_adapter** out);
/* Frees the adapter; NULL is allowed. */
void comac_adapter_destroy(comac_adapter* a);

/* Pushes the next frame, replacing the previous one and its results.
 *   points    n rows of `stride` floats (stride >= 4): x, y, z (metres, LiDAR frame), intensity.
 *   image_rgb h x w x 3 floats, interleaved RGB (HWC, row-major), each in [0, 1]; NULL: no camera
 *             image (the 2D network is not run; the fused prediction is the 3D one).
 *   h, w      the image size in pixels (also without an image: it decides which points are in view).
 *   P         3 x 4 row-major camera projection (KITTI's P2).
 *   Tr        3 x 4 row-major LiDAR -> rectified camera transform (KITTI's Tr_velo_to_cam with
 *             R0_rect applied); pixel = P * [Tr; 0 0 0 1] * [x y z 1].
 * Non-finite values, image values outside [0, 1] and bad sizes are COMAC_ERROR_INVALID_ARGUMENT. */
comac_status comac_adapter_push_frame(comac_adapter* a, const float* points, int64_t n, int stride,
                                      const float* image_rgb, int h, int w, const float* P, const float* Tr);

/* The pushed frame's ego pose: `pose` is a 4 x 4 row-major world-from-LiDAR rigid transform
 * (metres), so a point p of the frame is at pose * [p 1] in the sequence's world frame. Latte
 * (beyond the paper) needs one on every frame, to move its window of past frames into the
 * current one; other methods ignore it. Pushing a frame clears it. Non-finite values, a last row
 * other than 0 0 0 1 or a rotation part that is not orthonormal (within 1e-4) are
 * COMAC_ERROR_INVALID_ARGUMENT; without a pushed frame COMAC_ERROR_STATE. */
comac_status comac_adapter_set_pose(comac_adapter* a, const double* pose);

/* Predicts the pushed frame with the current weights, then adapts on it (the one-pass protocol:
 * the results are the prediction made before adapting). A frame with no point in view is not
 * adapted on. */
comac_status comac_adapter_step(comac_adapter* a);
/* Predicts the pushed frame with the current weights, without adapting. */
comac_status comac_adapter_predict(comac_adapter* a);

/* The asynchronous mode, for a sensor that does not wait (on = 1; 0: back to synchronous
 * steps). From then on comac_adapter_step predicts the pushed frame with the newest weights the
 * adapter's background thread has published, hands the frame to that thread and returns; the
 * thread adapts on the newest frame handed to it whenever its previous step is done (frames
 * pushed while it is busy are predicted, not adapted on) and publishes its weights between two
 * predictions, never during one. Two threads then: the caller's and the adapter's own, each
 * running the kernels on one core. Switching off, saving and loading wait for the thread's
 * current step. An error in the background thread is returned by the next call that predicts
 * (the adapter is then unusable: destroy it). */
comac_status comac_adapter_set_async(comac_adapter* a, int on);

/* The last step's or predict's per-point labels (argmax of `modality`'s probabilities), n = the
 * pushed frame's point count; COMAC_LABEL_NONE for points out of view. */
comac_status comac_adapter_labels(const comac_adapter* a, int modality, int32_t* out, int64_t n);
/* The same as probabilities, n x classes row-major, classes = comac_adapter_num_classes;
 * a row of zeros for a point out of view. COMAC_MODALITY_2D needs a frame with an image. */
comac_status comac_adapter_probabilities(const comac_adapter* a, int modality, float* out, int64_t n,
                                         int classes);
/* The number of classes the source model predicts (11 for comac's benchmarks); 0 for NULL. */
int comac_adapter_num_classes(const comac_adapter* a);

/* The adaptation state (weights, optimizer moments, queues, random generators) to a file, and
 * back into an adapter created with the same checkpoint, method and settings: it then continues
 * bit-identically. A state of another method or model is COMAC_ERROR_INVALID_ARGUMENT; after a
 * failed load the adapter's state is unspecified (load again, or destroy it). The pushed frame
 * stays; the results of the last step or predict are dropped. */
comac_status comac_adapter_save_state(const comac_adapter* a, const char* path);
comac_status comac_adapter_load_state(comac_adapter* a, const char* path);

#ifdef __cplusplus
}
#endif

#endif /* COMAC_CAPI_COMAC_H */
