// The oddsweep executable: the engine's command line with the models of studies/ registered.
#include "cli.hpp"
#include "register.hpp"

#include <csignal>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

int main(int argc, char** argv) {
  // A closed pipe on stdout or stderr (`oddsweep run ... | head -1`) must not end a run: the
  // writes fail (EPIPE) and the progress lines vanish, the jobs and the file do not. A
  // file-size limit (`ulimit -f`, RLIMIT_FSIZE) must not kill it either: the write fails with
  // EFBIG, which every write path reports as for a full disk (exit 3, the journal kept).
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGXFSZ, SIG_IGN);
#if defined(__GLIBC__)
  // Freed blocks of up to 32 MiB stay in the heap for the next job instead of going back to the
  // system. glibc serves large blocks by mmap and unmaps them on free (its threshold adapts
  // only upwards from 128 KiB, to the largest block freed so far), so the sparse LU of every
  // quasistatic wall solve faulted its buffers in afresh: configs/odd_ratio.yaml had 88,000
  // page faults and a third of its CPU time in them (bench/README.md#the-lattice-studies).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
  oddsweep::ModelRegistry registry;
  oddsweep::studies::register_models(registry);
  return oddsweep::run_cli(argc, argv, registry);
}
