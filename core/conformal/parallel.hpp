#pragma once
// When the stage's loops go parallel. OpenMP threads spin at every barrier, and on a busy
// 2-core machine a small mesh's loops became ten times slower with two threads than with one;
// below this many items a loop runs on one thread.
namespace colonflat::conformal {

constexpr long kParallelItems = 200000;

}  // namespace colonflat::conformal
