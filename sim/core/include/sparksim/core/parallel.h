// Parallel loops whose iterations always run to their end.
//
// A TBB loop nested in work that another task's error cancels (a pipeline, a task group)
// returns early and without an error: the iterations not yet started never run, and those
// under way see their own nested loops (rendering, OpenCV's) cut short. Work that writes files
// must not go on from there as if complete.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <vector>

namespace sparksim {

// Runs body(i) for every i in [0, n), one index per task, in a TBB context of its own (a
// cancellation from outside does not reach it), and returns each index's error, null where
// body(i) returned. An error in one index does not stop the others.
std::vector<std::exception_ptr> ParallelForEachIndex(std::size_t n,
                                                     const std::function<void(std::size_t)>& body);

// The first error in index order, rethrown; nothing when there is none.
void RethrowFirst(const std::vector<std::exception_ptr>& errors);

}  // namespace sparksim
