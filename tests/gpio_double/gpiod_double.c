// SPDX-License-Identifier: Apache-2.0
// A test double of the GPIO chip for bimprojd's process tests, preloaded (LD_PRELOAD) in front of
// the real libgpiod. The test machines' kernels have neither gpio-sim nor gpio-mockup (no
// configfs), so without it the daemon's real GPIO code path (daemon/src/backends.cpp, GpiodGpio)
// could only ever be tested to fail on a missing chip. It implements exactly the libgpiod v1.6
// calls bimprojd makes (`nm -D bimprojd | grep gpiod`), with their documented semantics, and is
// backed by a directory the test controls ($BIMPROJ_GPIO_DOUBLE_DIR):
//
//   line<N>     the physical level of line N, "0" or "1". Outputs are written by the daemon
//               through this library (active-low applied, as the kernel would); the interlock
//               input is written by the test (write a temporary file and rename it over).
//   edges       a FIFO: one byte written by the test = one edge on an event line; its read end is
//               the line's event fd, so the daemon's poll() wakes on it exactly as on a kernel
//               line-event fd.
//   outputs.log one line per output write: "<CLOCK_MONOTONIC ns> <offset> <level>", so the test
//               can time when the projector's power and blank lines changed.
//
// Only the chip named by $BIMPROJ_GPIO_DOUBLE_CHIP (default "bimproj-double") exists; any other
// name fails like a missing chip (ENOENT). It is never built into or installed with bimprojd.
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <gpiod.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define MAX_LINES 64

struct gpiod_line {
  struct gpiod_chip* chip;
  unsigned offset;
  int requested;  // 0 none, 1 output, 2 events
  int active_low;
  int last_logical;  // for the edge type of the next event
  int level;         // the output's physical level as last written, -1 before the first
};

struct gpiod_chip {
  char dir[PATH_MAX];
  int edges_fd;
  struct gpiod_line lines[MAX_LINES];
};

static const char* chip_name(void) {
  const char* n = getenv("BIMPROJ_GPIO_DOUBLE_CHIP");
  return n && *n ? n : "bimproj-double";
}

static int path_of(const struct gpiod_chip* c, const char* leaf, char* out, size_t n) {
  const int k = snprintf(out, n, "%s/%s", c->dir, leaf);
  return k > 0 && (size_t)k < n ? 0 : -1;
}

// The physical level of a line from its file: 0/1, or -1 with errno.
static int read_level(const struct gpiod_line* l) {
  char leaf[32], p[PATH_MAX], buf[8];
  snprintf(leaf, sizeof leaf, "line%u", l->offset);
  if (path_of(l->chip, leaf, p, sizeof p) != 0) {
    errno = ENAMETOOLONG;
    return -1;
  }
  const int fd = open(p, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  const ssize_t r = read(fd, buf, sizeof buf - 1);
  const int e = errno;
  close(fd);
  if (r <= 0) {
    errno = r < 0 ? e : EIO;
    return -1;
  }
  if (buf[0] != '0' && buf[0] != '1') {
    errno = EIO;
    return -1;
  }
  return buf[0] - '0';
}

// Outputs: the file and the log change only with the level (bimprojd drives its outputs on
// every loop iteration; the log is for the test to see each change, not each call).
static int write_level(struct gpiod_line* l, int level) {
  if (l->level == level) return 0;
  char leaf[32], p[PATH_MAX], tmp[PATH_MAX + 8];
  snprintf(leaf, sizeof leaf, "line%u", l->offset);
  if (path_of(l->chip, leaf, p, sizeof p) != 0) {
    errno = ENAMETOOLONG;
    return -1;
  }
  snprintf(tmp, sizeof tmp, "%s.tmp", p);
  const int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return -1;
  const char ch = level ? '1' : '0';
  const ssize_t w = write(fd, &ch, 1);
  close(fd);
  if (w != 1 || rename(tmp, p) != 0) return -1;  // readers see the old or the new level, never none
  l->level = level;
  char logp[PATH_MAX];
  if (path_of(l->chip, "outputs.log", logp, sizeof logp) == 0) {
    FILE* f = fopen(logp, "ae");
    if (f) {
      struct timespec ts;
      clock_gettime(CLOCK_MONOTONIC, &ts);
      fprintf(f, "%lld %u %d\n", (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec, l->offset, level);
      fclose(f);
    }
  }
  return 0;
}

struct gpiod_chip* gpiod_chip_open_lookup(const char* descr) {
  const char* dir = getenv("BIMPROJ_GPIO_DOUBLE_DIR");
  if (!descr || strcmp(descr, chip_name()) != 0 || !dir || !*dir) {
    errno = ENOENT;
    return NULL;
  }
  struct gpiod_chip* c = calloc(1, sizeof *c);
  if (!c) return NULL;
  if ((size_t)snprintf(c->dir, sizeof c->dir, "%s", dir) >= sizeof c->dir) {
    free(c);
    errno = ENAMETOOLONG;
    return NULL;
  }
  c->edges_fd = -1;
  for (unsigned i = 0; i < MAX_LINES; ++i) {
    c->lines[i].chip = c;
    c->lines[i].offset = i;
    c->lines[i].level = -1;
  }
  return c;
}

void gpiod_chip_close(struct gpiod_chip* chip) {
  if (!chip) return;
  if (chip->edges_fd >= 0) close(chip->edges_fd);
  free(chip);
}

struct gpiod_line* gpiod_chip_get_line(struct gpiod_chip* chip, unsigned int offset) {
  if (!chip || offset >= MAX_LINES) {
    errno = EINVAL;
    return NULL;
  }
  return &chip->lines[offset];
}

int gpiod_line_request_output_flags(struct gpiod_line* line, const char* consumer, int flags, int default_val) {
  (void)consumer;
  if (!line || line->requested) {
    errno = EBUSY;
    return -1;
  }
  line->active_low = (flags & GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW) != 0;
  if (write_level(line, (default_val != 0) ^ line->active_low) != 0) return -1;
  line->requested = 1;
  return 0;
}

int gpiod_line_request_both_edges_events_flags(struct gpiod_line* line, const char* consumer, int flags) {
  (void)consumer;
  if (!line || line->requested) {
    errno = EBUSY;
    return -1;
  }
  struct gpiod_chip* c = line->chip;
  char p[PATH_MAX];
  if (path_of(c, "edges", p, sizeof p) != 0) {
    errno = ENAMETOOLONG;
    return -1;
  }
  if (mkfifo(p, 0600) != 0 && errno != EEXIST) return -1;
  // Read-write: open() does not wait for a writer, and the fd never reads EOF between writers.
  if (c->edges_fd < 0 && (c->edges_fd = open(p, O_RDWR | O_NONBLOCK | O_CLOEXEC)) < 0) return -1;
  line->active_low = (flags & GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW) != 0;
  const int v = read_level(line);
  if (v < 0) return -1;  // the test creates the input's level before the daemon starts
  line->last_logical = v ^ line->active_low;
  line->requested = 2;
  return 0;
}

int gpiod_line_event_get_fd(struct gpiod_line* line) {
  if (!line || line->requested != 2) {
    errno = EPERM;
    return -1;
  }
  return line->chip->edges_fd;
}

int gpiod_line_event_read(struct gpiod_line* line, struct gpiod_line_event* event) {
  if (!line || line->requested != 2 || !event) {
    errno = EINVAL;
    return -1;
  }
  char b;
  const ssize_t r = read(line->chip->edges_fd, &b, 1);
  if (r != 1) {
    if (r == 0) errno = EIO;
    return -1;
  }
  const int v = read_level(line);
  if (v < 0) return -1;
  const int logical = v ^ line->active_low;
  clock_gettime(CLOCK_MONOTONIC, &event->ts);
  // Like the kernel's, an edge the level no longer shows (a bounce) still reports a type.
  event->event_type = logical >= line->last_logical ? GPIOD_LINE_EVENT_RISING_EDGE : GPIOD_LINE_EVENT_FALLING_EDGE;
  line->last_logical = logical;
  return 0;
}

int gpiod_line_get_value(struct gpiod_line* line) {
  if (!line || !line->requested) {
    errno = EPERM;
    return -1;
  }
  const int v = read_level(line);
  return v < 0 ? -1 : v ^ line->active_low;
}

int gpiod_line_set_value(struct gpiod_line* line, int value) {
  if (!line || line->requested != 1) {
    errno = EPERM;
    return -1;
  }
  return write_level(line, (value != 0) ^ line->active_low);
}
