#pragma once
// Faults injected into a frame source, to measure how tracking survives them (`hulltrack
// bench --accuracy --faults`): a blank frame (every camera shows the empty scene), a frame
// of noise (every camera uniform random grey levels) and one camera's frame from another
// time (camera 0 shows its frame from `lag` frames before).
#include <map>
#include <memory>

#include "hulltrack/pipeline.hpp"

namespace hulltrack::accuracy {

enum class Fault { Blank, Noise, StaleCamera };
const char* faultName(Fault f);  // "blank", "noise", "stale camera"

// Reads `inner` and replaces the frames named in `faults` (source frame index -> fault);
// a stale camera shows its frame from `lag` frames before (its first frame before that).
// `inner` must outlive the result.
std::unique_ptr<PipelineSource> makeFaultySource(PipelineSource& inner,
                                                 std::map<int, Fault> faults, int lag = 10);

}  // namespace hulltrack::accuracy
