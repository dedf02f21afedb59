// The asynchronous mode for two cores over a stream (comac adapt --realtime HZ --async), on
// the two threads of runner/async_engine.h. The calling thread is the predicting one: frames
// arrive on the clock, each is predicted on arrival with the newest weights published to it,
// and handed to the adapting thread. Weights change only between two predictions (a
// prediction never sees half an update); the predicting path takes no lock shared with the
// adapting thread and, once its pool is warm, nothing from the system (the results count it).
// Each sequence is a drive: recorded before its clock starts, and at its end the adapting
// thread finishes its step before the next one starts.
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
