// The C API (comac.h) over methods::Method: every entry point runs its body under one guard
// that turns any exception into a status code and a message, so nothing is thrown across C.
#include "comac/capi/comac.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <new>
#include <optional>
#include <string>

#include "comac/capi/sensor_frame.h"
#include "comac/data/classes.h"
#include "comac/eval/segment_eval.h"
#include "comac/methods/method.h"
#include "comac/methods/run_settings.h"
#include "comac/methods/runner/async_engine.h"
#include "comac/models/adapt_settings.h"
#include "tensor/error.h"
#include "tensor/threads.h"

using namespace comac;

struct comac_adapter {
  models::SourceModel source;
  std::string method_name;
  json::Value settings;  // the method's, as built (the asynchronous mode builds it again)
  uint64_t seed = 0;
  std::unique_ptr<methods::Method> method;
  std::optional<capi::SensorFrame> frame;
  std::optional<methods::FrameResult> result;  // of the pushed frame
  mutable std::string error;  // set by calls that take the adapter as const, too
  int64_t frames_pushed = 0;  // each frame's index, which errors name (a NaN loss at frame 12)
  // The asynchronous mode: its two threads (declared last: stopped before the rest goes).
  std::unique_ptr<methods::AsyncEngine> engine;
  int64_t frames_async = 0;
};

namespace {

thread_local std::string g_error;  // failures of calls without an adapter

// A failure with its own status (comac::Error is COMAC_ERROR_INVALID_ARGUMENT).
struct Failure {
  comac_status status;
  std::string message;
};

template <class... Parts>
[[noreturn]] void fail(comac_status status, const Parts&... parts) {
  throw Failure{status, str(parts...)};
}

void require(bool ok, const char* argument, const char* problem) {
  if (!ok) fail(COMAC_ERROR_INVALID_ARGUMENT, argument, " ", problem);
}

void set_error(std::string& slot, const char* fn, const char* message) noexcept {
  try {
    slot = std::string(fn) + ": " + message;
  } catch (...) {
    slot.clear();  // out of memory for the message itself: the status still tells
  }
}

// Runs `body`, returning COMAC_OK or the status of what it threw, its message in `slot`.
template <class F>
comac_status guarded(std::string& slot, const char* fn, F&& body) noexcept {
  slot.clear();
  try {
    body();
    return COMAC_OK;
  } catch (const Failure& f) {
    set_error(slot, fn, f.message.c_str());
    return f.status;
  } catch (const Error& e) {
    set_error(slot, fn, e.what());
    return COMAC_ERROR_INVALID_ARGUMENT;
  } catch (const std::bad_alloc&) {
    set_error(slot, fn, "out of memory");
    return COMAC_ERROR_INTERNAL;
  } catch (const std::exception& e) {
    set_error(slot, fn, e.what());
    return COMAC_ERROR_INTERNAL;
  } catch (...) {
    set_error(slot, fn, "unknown exception");
    return COMAC_ERROR_INTERNAL;
  }
}

// The same on an adapter: its own message slot, or the thread's when it is NULL.
template <class A, class F>
comac_status guarded_on(A* a, const char* fn, F&& body) noexcept {
  if (!a) {
    set_error(g_error, fn, "a (the adapter) is NULL");
    return COMAC_ERROR_INVALID_ARGUMENT;
  }
  return guarded(a->error, fn, [&] { body(*a); });
}

void require_readable(const char* path, const char* what) {
  if (!std::ifstream(path, std::ios::binary)) fail(COMAC_ERROR_IO, "cannot read ", what, " '", path, "'");
}

// The settings for `method`: the checkpoint preset's, then `text` over them, checked whole
// (methods/run_settings.h, the command line's grammar). `text` may only name this method:
// settings for another one would be dropped without effect.
json::Value method_settings(const models::Preset& preset, const std::string& method, const char* text) {
  const json::Value adapt = methods::resolve_run_settings(preset.adapt, text ? text : "", "settings", {method},
                                                          methods::Prefixes::OnlyTheseRuns);
  return adapt.has(method) ? adapt.at(method) : json::Value();
}

// The result's probabilities of `modality` [points in view, C] (undefined: no point in view).
Tensor modality_probabilities(const comac_adapter& a, int modality) {
  require(modality >= COMAC_MODALITY_FUSED && modality <= COMAC_MODALITY_3D, "modality", "is not a comac_modality");
  if (!a.result) fail(COMAC_ERROR_STATE, "no prediction yet: call comac_adapter_step or comac_adapter_predict");
  const methods::FrameResult& r = *a.result;
  if (modality == COMAC_MODALITY_2D && !a.frame->frame.image.defined())
    fail(COMAC_ERROR_INVALID_ARGUMENT, "modality COMAC_MODALITY_2D: the frame was pushed without an image");
  if (a.frame->in_view.empty()) return Tensor();
  const Tensor p = modality == COMAC_MODALITY_2D   ? r.prob2d
                   : modality == COMAC_MODALITY_3D ? r.prob3d
                                                   : eval::fused_probabilities(r.prob2d, r.prob3d);
  if (!p.defined()) fail(COMAC_ERROR_INTERNAL, "method '", a.method_name, "' gave no prediction of this modality");
  check_shape(p, {static_cast<int64_t>(a.frame->in_view.size()), data::kNumClasses}, "the method's probabilities");
  return p;
}

void require_points(const comac_adapter& a, int64_t n) {
  if (!a.frame) fail(COMAC_ERROR_STATE, "no frame pushed");
  if (n != a.frame->input_points)
    fail(COMAC_ERROR_INVALID_ARGUMENT, "n is ", n, " but the pushed frame has ", a.frame->input_points, " points");
}

comac_status run(comac_adapter* a, const char* fn, bool adapt) {
  return guarded_on(a, fn, [&](comac_adapter& ad) {
    if (!ad.frame) fail(COMAC_ERROR_STATE, "no frame pushed: call comac_adapter_push_frame first");
    ad.result.reset();
    if (ad.frame->in_view.empty()) {  // nothing to predict or adapt on
      ad.result.emplace();
      return;
    }
    if (!ad.engine) {
      ad.result = adapt ? ad.method->step(ad.frame->frame) : ad.method->predict(ad.frame->frame);
      return;
    }
    ScopedThreadCount one_core(1);  // the other core is the adapting thread's
    methods::Method& predictor = ad.engine->predictor(ad.frames_async);
    if (adapt) ad.engine->hand_over(ad.frame->frame, ad.frames_async);
    ad.frames_async++;
    ad.result = predictor.predict(ad.frame->frame);
  });
}

}  // namespace

extern "C" {

const char* comac_last_error(const comac_adapter* a) { return a ? a->error.c_str() : g_error.c_str(); }

comac_status comac_adapter_create(const char* checkpoint_path, const char* method, const char* settings,
                                  uint64_t seed, comac_adapter** out) {
  return guarded(g_error, "comac_adapter_create", [&] {
    require(out != nullptr, "out", "is NULL");
    *out = nullptr;
    require(checkpoint_path != nullptr, "checkpoint_path", "is NULL");
    require(method != nullptr, "method", "is NULL");
    require_readable(checkpoint_path, "checkpoint");
    auto a = std::make_unique<comac_adapter>();
    a->source = models::load_source_for_adapt(checkpoint_path);
    a->method_name = method;
    a->settings = method_settings(a->source.preset, method, settings);
    a->seed = seed;
    a->method = methods::make_method(method, a->source, a->settings, seed);
    *out = a.release();
  });
}

void comac_adapter_destroy(comac_adapter* a) { delete a; }

comac_status comac_adapter_push_frame(comac_adapter* a, const float* points, int64_t n, int stride,
                                      const float* image_rgb, int h, int w, const float* P, const float* Tr) {
  return guarded_on(a, "comac_adapter_push_frame", [&](comac_adapter& ad) {
    ad.frame.reset();
    ad.result.reset();
    require(points != nullptr || n == 0, "points", "is NULL");
    require(n >= 0, "n", "is negative");
    require(stride >= 4, "stride", "is below 4 (x, y, z, intensity)");
    require(h > 0 && w > 0, "h, w", "must be positive (the image size decides which points are in view)");
    require(P != nullptr, "P", "is NULL");
    require(Tr != nullptr, "Tr", "is NULL");
    ad.frame = capi::sensor_frame(points, n, stride, image_rgb, h, w, P, Tr);
    ad.frame->frame.index = ad.frames_pushed++;
  });
}

comac_status comac_adapter_set_pose(comac_adapter* a, const double* pose) {
  return guarded_on(a, "comac_adapter_set_pose", [&](comac_adapter& ad) {
    if (!ad.frame) fail(COMAC_ERROR_STATE, "no frame pushed: call comac_adapter_push_frame first");
    require(pose != nullptr, "pose", "is NULL");
    for (int i = 0; i < 16; ++i) require(std::isfinite(pose[i]), "pose", "holds a non-finite value");
    require(pose[12] == 0 && pose[13] == 0 && pose[14] == 0 && pose[15] == 1, "pose",
            "has a last row other than 0 0 0 1 (not a rigid transform)");
    for (int r = 0; r < 3; ++r)  // R R^T = I: a rotation, no scale or shear
      for (int c = 0; c < 3; ++c) {
        double dot = 0;
        for (int k = 0; k < 3; ++k) dot += pose[4 * r + k] * pose[4 * c + k];
        require(std::fabs(dot - (r == c ? 1.0 : 0.0)) <= 1e-4, "pose",
                "has a rotation part that is not orthonormal (not a rigid transform)");
      }
    std::copy(pose, pose + 16, ad.frame->frame.pose.begin());
    ad.frame->frame.has_pose = true;
  });
}

comac_status comac_adapter_step(comac_adapter* a) { return run(a, "comac_adapter_step", true); }

comac_status comac_adapter_set_async(comac_adapter* a, int on) {
  return guarded_on(a, "comac_adapter_set_async", [&](comac_adapter& ad) {
    require(on == 0 || on == 1, "on", "is neither 0 nor 1");
    if (on && !ad.engine) {
      ad.engine = std::make_unique<methods::AsyncEngine>(
          *ad.method, [&ad] { return methods::make_method(ad.method_name, ad.source, ad.settings, ad.seed); });
      ad.frames_async = 0;
    } else if (!on && ad.engine) {
      std::unique_ptr<methods::AsyncEngine> engine = std::move(ad.engine);
      engine->drain();  // rethrows the background thread's error, if any
    }
  });
}
comac_status comac_adapter_predict(comac_adapter* a) { return run(a, "comac_adapter_predict", false); }

comac_status comac_adapter_labels(const comac_adapter* a, int modality, int32_t* out, int64_t n) {
  return guarded_on(a, "comac_adapter_labels", [&](const comac_adapter& ad) {
    require(out != nullptr, "out", "is NULL");
    require_points(ad, n);
    const Tensor p = modality_probabilities(ad, modality);
    for (int64_t i = 0; i < n; ++i) out[i] = COMAC_LABEL_NONE;
    if (!p.defined()) return;
    const IntTensor labels = eval::argmax_rows(p);
    for (size_t j = 0; j < ad.frame->in_view.size(); ++j) out[ad.frame->in_view[j]] = labels[j];
  });
}

comac_status comac_adapter_probabilities(const comac_adapter* a, int modality, float* out, int64_t n,
                                         int classes) {
  return guarded_on(a, "comac_adapter_probabilities", [&](const comac_adapter& ad) {
    require(out != nullptr, "out", "is NULL");
    require_points(ad, n);
    if (classes != data::kNumClasses)
      fail(COMAC_ERROR_INVALID_ARGUMENT, "classes is ", classes, " but the model predicts ", data::kNumClasses);
    const Tensor p = modality_probabilities(ad, modality);
    for (int64_t i = 0; i < n * classes; ++i) out[i] = 0.0f;
    if (!p.defined()) return;
    for (size_t j = 0; j < ad.frame->in_view.size(); ++j)
      for (int c = 0; c < classes; ++c) out[ad.frame->in_view[j] * classes + c] = p[j * classes + c];
  });
}

int comac_adapter_num_classes(const comac_adapter* a) { return a ? data::kNumClasses : 0; }

comac_status comac_adapter_save_state(const comac_adapter* a, const char* path) {
  return guarded_on(a, "comac_adapter_save_state", [&](const comac_adapter& ad) {
    require(path != nullptr, "path", "is NULL");
    if (ad.engine) ad.engine->drain();  // the background step in progress belongs to the state
    ag::Checkpoint ck;
    ad.method->save_state(ck);
    try {
      ck.save(path);
    } catch (const Error& e) {
      fail(COMAC_ERROR_IO, e.what());
    }
  });
}

comac_status comac_adapter_load_state(comac_adapter* a, const char* path) {
  return guarded_on(a, "comac_adapter_load_state", [&](comac_adapter& ad) {
    require(path != nullptr, "path", "is NULL");
    require_readable(path, "state file");
    if (ad.engine) ad.engine->drain();
    ad.method->load_state(ag::Checkpoint::load(path));
    if (ad.engine) ad.engine->republish();  // the predicting copies take the loaded weights
    ad.result.reset();  // a prediction of the weights before
  });
}

}  // extern "C"
