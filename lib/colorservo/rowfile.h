/* colorservo — an output file written in whole rows (CSV telemetry, ground truth).
 *
 * Contract
 *  - Opening refuses anything but a regular file unless cfg.allow_special: the path
 *    must not be a symlink (never followed), a device, a FIFO or a socket. A new file
 *    is created (mode 0666 & ~umask); an existing regular file is truncated only after
 *    it was checked to be one. Opening never blocks (a FIFO without a reader fails
 *    with ENXIO even when allowed).
 *  - A row is built with cs_rowfile_printf (any number of calls) and goes to the file
 *    with cs_rowfile_commit in one write(2): a process that exits or crashes at any
 *    moment leaves only whole committed rows. A SIGKILL is the exception Linux makes:
 *    it checks fatal signals between the pages one write(2) copies, so a kill can cut
 *    the last row at a 4096-byte boundary of the file (then the file ends without a
 *    newline; readers drop such a last line). A failed or short write (disk full, EIO) truncates a
 *    regular file back to the end of the last whole row and returns CS_ERR_IO; the
 *    file then refuses further rows (CS_ERR_STATE).
 *  - Errors carry the system's text in cs_rowfile_error ("write run.csv: No space left
 *    on device"). The library never prints.
 */
#ifndef COLORSERVO_ROWFILE_H
#define COLORSERVO_ROWFILE_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  const char *path;        /* copied */
  bool allow_special;      /* accept devices, FIFOs and symlinks (followed) */
} cs_rowfile_config;

typedef struct cs_rowfile cs_rowfile;

/* Opens cfg->path for writing. CS_ERR_ARG (NULL or empty path), CS_ERR_IO (the
 * system refused, or the path is not a regular file and allow_special is false); err
 * (when given) receives the reason naming the path. */
cs_status cs_rowfile_open (const cs_rowfile_config *cfg, cs_rowfile **out, char *err,
    size_t errlen);
/* Appends printf-formatted text to the pending row. CS_ERR_NOMEM, CS_ERR_ARG. */
cs_status cs_rowfile_printf (cs_rowfile *f, const char *fmt, ...)
    __attribute__ ((format (printf, 2, 3)));
/* Writes the pending row(s) in one write(2) and empties the buffer. CS_OK (also with
 * nothing pending), CS_ERR_IO (see above), CS_ERR_STATE after an earlier failure. */
cs_status cs_rowfile_commit (cs_rowfile *f);
/* Discards what is pending, closes and frees; returns the close status (CS_ERR_IO).
 * NULL is a no-op (CS_OK). */
cs_status cs_rowfile_close (cs_rowfile *f);
/* The last error ("" when none). */
const char *cs_rowfile_error (const cs_rowfile *f);
/* Bytes committed so far. */
uint64_t cs_rowfile_size (const cs_rowfile *f);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_ROWFILE_H */
