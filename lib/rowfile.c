/* colorservo — output files written in whole rows; see colorservo/rowfile.h. */
#define _GNU_SOURCE
#include "colorservo/rowfile.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct cs_rowfile {
  int fd;
  char *path;
  bool regular;
  bool failed;
  char *buf;
  size_t len, cap;
  uint64_t committed;
  char err[512];
};

static const char *
kind_of (mode_t m)
{
  return S_ISCHR (m) ? "a character device" : S_ISBLK (m) ? "a block device" :
      S_ISFIFO (m) ? "a FIFO" : S_ISSOCK (m) ? "a socket" : S_ISDIR (m) ? "a directory" :
      S_ISLNK (m) ? "a symbolic link" : "not a regular file";
}

static void
set_err (char *err, size_t errlen, const char *fmt, ...)
{
  if (!err || !errlen)
    return;
  va_list ap;
  va_start (ap, fmt);
  vsnprintf (err, errlen, fmt, ap);
  va_end (ap);
}

cs_status
cs_rowfile_open (const cs_rowfile_config *cfg, cs_rowfile **out, char *err,
    size_t errlen)
{
  set_err (err, errlen, "%s", "");
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (!cfg || !cfg->path || !cfg->path[0]) {
    set_err (err, errlen, "no output path");
    return CS_ERR_ARG;
  }
  const char *path = cfg->path;
  if (!cfg->allow_special) {
    struct stat ls;
    if (lstat (path, &ls) == 0 && !S_ISREG (ls.st_mode)) {
      set_err (err, errlen, "%s is %s, not a regular file (refused: it would be "
          "overwritten or block)", path, kind_of (ls.st_mode));
      return CS_ERR_IO;
    }
  }
  int flags = O_WRONLY | O_CREAT | O_CLOEXEC | O_NONBLOCK |
      (cfg->allow_special ? 0 : O_NOFOLLOW);
  int fd = open (path, flags, 0666);
  if (fd < 0) {
    int e = errno;
    if (e == ELOOP && !cfg->allow_special)
      set_err (err, errlen, "%s is a symbolic link (refused)", path);
    else if (e == ENXIO)
      set_err (err, errlen, "open %s: no reader on this FIFO", path);
    else
      set_err (err, errlen, "open %s: %s", path, strerror (e));
    return CS_ERR_IO;
  }
  struct stat st;
  if (fstat (fd, &st) != 0 || (!cfg->allow_special && !S_ISREG (st.st_mode))) {
    set_err (err, errlen, "%s is %s, not a regular file (refused)", path,
        kind_of (st.st_mode));
    close (fd);
    return CS_ERR_IO;
  }
  bool regular = S_ISREG (st.st_mode);
  if (regular && ftruncate (fd, 0) != 0) {
    set_err (err, errlen, "truncate %s: %s", path, strerror (errno));
    close (fd);
    return CS_ERR_IO;
  }
  /* Writes block from here (a FIFO with a reader, a device that was asked for). */
  int fl = fcntl (fd, F_GETFL);
  if (fl >= 0)
    fcntl (fd, F_SETFL, fl & ~O_NONBLOCK);
  cs_rowfile *f = calloc (1, sizeof *f);
  if (!f || !(f->path = strdup (path))) {
    free (f);
    close (fd);
    return CS_ERR_NOMEM;
  }
  f->fd = fd;
  f->regular = regular;
  *out = f;
  return CS_OK;
}

cs_status
cs_rowfile_printf (cs_rowfile *f, const char *fmt, ...)
{
  if (!f || !fmt)
    return CS_ERR_ARG;
  for (;;) {
    va_list ap;
    va_start (ap, fmt);
    size_t room = f->cap - f->len;
    int n = vsnprintf (f->buf ? f->buf + f->len : NULL, room, fmt, ap);
    va_end (ap);
    if (n < 0)
      return CS_ERR_ARG;
    if ((size_t) n < room) {
      f->len += (size_t) n;
      return CS_OK;
    }
    size_t want = f->cap ? f->cap : 256;
    while (want < f->len + (size_t) n + 1)
      want *= 2;
    char *nb = realloc (f->buf, want);
    if (!nb)
      return CS_ERR_NOMEM;
    f->buf = nb;
    f->cap = want;
  }
}

cs_status
cs_rowfile_commit (cs_rowfile *f)
{
  if (!f)
    return CS_ERR_ARG;
  if (f->failed)
    return CS_ERR_STATE;
  size_t done = 0;
  while (done < f->len) {
    ssize_t w = write (f->fd, f->buf + done, f->len - done);
    if (w < 0 && errno == EINTR)
      continue;
    if (w <= 0) {
      int e = w < 0 ? errno : EIO;
      snprintf (f->err, sizeof f->err, "write %s: %s", f->path, strerror (e));
      f->failed = true;
      f->len = 0;
      /* a cut row must not stay: back to the last whole one */
      if (f->regular && done > 0 && ftruncate (f->fd, (off_t) f->committed) == 0)
        lseek (f->fd, (off_t) f->committed, SEEK_SET);
      return CS_ERR_IO;
    }
    done += (size_t) w;
  }
  f->committed += f->len;
  f->len = 0;
  return CS_OK;
}

cs_status
cs_rowfile_close (cs_rowfile *f)
{
  if (!f)
    return CS_OK;
  cs_status st = close (f->fd) == 0 ? CS_OK : CS_ERR_IO;
  free (f->buf);
  free (f->path);
  free (f);
  return st;
}

const char *
cs_rowfile_error (const cs_rowfile *f)
{
  return f ? f->err : "";
}

uint64_t
cs_rowfile_size (const cs_rowfile *f)
{
  return f ? f->committed : 0;
}
