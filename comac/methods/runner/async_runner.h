// The asynchronous mode for two cores (comac adapt --realtime HZ --async). The calling thread
// is the predicting one: frames arrive on the clock, each is predicted on arrival by one of
// three predicting copies of the method with the newest weights published to it, and handed
// to the adapting thread, which steps the method on the newest frame it was handed whenever
// it is free and publishes the models predict() reads (Method::prediction_models) into a free
// copy. Weights change only between two predictions (a prediction never sees half an
// update); the predicting path takes no lock shared with the adapting thread (the hand-overs
// are lock-free triple buffers, util/triple_index.h, and the adapting thread allocates from its
// own storage pool) and, once the pool is warm, allocates nothing from the system. Each thread
// runs its kernels on one core. Each sequence is a drive: its clock starts with it, and at its
// end the adapting thread finishes its step before the next one starts.
// What timing decides is the schedule (runner/async_schedule.h): recorded on the wall clock,
// or planned from a cost profile, or given; following a schedule gives the same bits every
// time, on any machine.
#pragma once
#include "comac/methods/runner.h"

namespace comac::methods {

// opt.async with opt.realtime_hz > 0 and opt.make_copy; not with a resumable state, the
// collapse guard, E-Test or diagnostics.
RunResult run_async(Method& adapter, data::Stream& stream, const RunOptions& opt);

}  // namespace comac::methods
