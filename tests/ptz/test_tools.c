/* The command-line tools end to end: colorservo-ptu-sim serves a simulated head on a
 * free loopback port, colorservo-ptz drives and queries it; bad arguments give exit
 * status 2 and a message; SIGTERM makes the simulator exit cleanly with its summary.
 * Skips (77) when the tools were not built. */
#define _GNU_SOURCE
#include <check.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char sim_path[1024], ptz_path[1024];

typedef struct {
  pid_t pid;
  FILE *out;
  int port;
} Proc;

static void
sim_start (Proc *p, const char *protocol, const char *transport, const char *logpath)
{
  int fds[2];
  ck_assert_int_eq (pipe (fds), 0);
  p->pid = fork ();
  ck_assert_int_ge (p->pid, 0);
  if (p->pid == 0) {
    dup2 (fds[1], 1);
    close (fds[0]);
    close (fds[1]);
    execl (sim_path, sim_path, "--protocol", protocol, transport, "0", "--duration", "20",
        "--quiet", "--log", logpath, (char *) NULL);
    _exit (127);
  }
  close (fds[1]);
  p->out = fdopen (fds[0], "r");
  char line[256] = "";
  ck_assert_ptr_nonnull (fgets (line, sizeof line, p->out));
  char *colon = strstr (line, "127.0.0.1:");
  ck_assert_msg (colon != NULL, "first line '%s'", line);
  p->port = atoi (colon + 10);
  ck_assert_int_gt (p->port, 0);
}

static int
sim_stop (Proc *p, char *summary, size_t len)
{
  kill (p->pid, SIGTERM);
  summary[0] = '\0';
  char line[256];
  while (fgets (line, sizeof line, p->out))
    if (strncmp (line, "exit:", 5) == 0)
      snprintf (summary, len, "%s", line);
  fclose (p->out);
  int st = 0;
  waitpid (p->pid, &st, 0);
  return WIFEXITED (st) ? WEXITSTATUS (st) : -1;
}

/* Runs colorservo-ptz with args; returns the exit status, stdout+stderr in out. */
static int
run_ptz (char *out, size_t len, const char *args)
{
  char cmd[1400];
  snprintf (cmd, sizeof cmd, "%s %s 2>&1", ptz_path, args);
  FILE *f = popen (cmd, "r");
  ck_assert_ptr_nonnull (f);
  size_t n = fread (out, 1, len - 1, f);
  out[n] = '\0';
  int st = pclose (f);
  return WIFEXITED (st) ? WEXITSTATUS (st) : -1;
}

static void
drive (const char *protocol, const char *transport, const char *scheme)
{
  Proc p;
  char logpath[] = "/tmp/cs-ptu-sim-log-XXXXXX";
  int lfd = mkstemp (logpath);
  ck_assert_int_ge (lfd, 0);
  close (lfd);
  sim_start (&p, protocol, transport, logpath);
  char args[256], out[2048];
  snprintf (args, sizeof args, "--device %s://127.0.0.1:%d --protocol %s goto 33.5 -12",
      scheme, p.port, protocol);
  ck_assert_msg (run_ptz (out, sizeof out, args) == 0, "goto: %s", out);
  /* The simulated head needs ~1 s to get there. */
  double pan = 0, tilt = 0;
  for (int k = 0; k < 30; k++) {
    usleep (100000);
    snprintf (args, sizeof args, "--device %s://127.0.0.1:%d --protocol %s query", scheme,
        p.port, protocol);
    ck_assert_msg (run_ptz (out, sizeof out, args) == 0, "query: %s", out);
    ck_assert_msg (sscanf (out, "pan=%lf tilt=%lf", &pan, &tilt) == 2, "query printed '%s'", out);
    if (fabs (pan - 33.5) < 0.1 && fabs (tilt + 12.0) < 0.1)
      break;
  }
  ck_assert_msg (fabs (pan - 33.5) < 0.1 && fabs (tilt + 12.0) < 0.1,
      "%s: pose %.3f,%.3f", protocol, pan, tilt);
  char summary[256];
  ck_assert_int_eq (sim_stop (&p, summary, sizeof summary), 0);
  ck_assert_msg (strstr (summary, "exit:") && !strstr (summary, " 0 queries"),
      "summary '%s'", summary);
  /* The log has the commands it received. */
  FILE *lf = fopen (logpath, "r");
  ck_assert_ptr_nonnull (lf);
  char line[256];
  int gotos = 0;
  while (fgets (line, sizeof line, lf))
    gotos += strstr (line, "recv goto") != NULL;
  fclose (lf);
  unlink (logpath);
  ck_assert_int_ge (gotos, 1);
}

START_TEST (test_tools_tcp_udp)
{
  drive ("pelco-d", "--tcp", "tcp");
  drive ("visca-ip", "--udp", "udp");
}
END_TEST

START_TEST (test_tools_errors)
{
  char out[2048];
  ck_assert_int_eq (run_ptz (out, sizeof out, "--device tcp://127.0.0.1:1 --protocol bogus query"), 2);
  ck_assert (strstr (out, "unknown protocol") != NULL);
  ck_assert_int_eq (run_ptz (out, sizeof out, "--device tcp://127.0.0.1:1 --protocol pelco-d goto 1"), 2);
  ck_assert_int_eq (run_ptz (out, sizeof out, "--device tcp://127.0.0.1:1 --protocol pelco-d spin"), 2);
  ck_assert_int_eq (run_ptz (out, sizeof out, "--device /dev/ttyCSNOSUCH0 --protocol visca query"), 1);
  ck_assert_msg (strstr (out, "/dev/ttyCSNOSUCH0") != NULL, "'%s'", out);
  ck_assert_int_eq (run_ptz (out, sizeof out, "--device /dev/ttyUSB0 --baud 1234 --protocol visca stop"), 2);
  /* ONVIF options: only with onvif, in range, a profile that is a token; a goto
   * beyond ±onvif-pan-range and a --max-rate not PAN[:TILT] deg/s in (0, 1000]:
   * each exit 2 with its message, before any connection (port 1: nothing there) */
  static const struct { const char *args, *says; } refused[] = {
    { "--device tcp://127.0.0.1:1 --protocol pelco-d --onvif-pan-range 50 query",
      "for --protocol onvif" },
    { "--device http://127.0.0.1:1/p --protocol onvif --onvif-tilt-range 0 query",
      "wants degrees" },
    { "--device http://127.0.0.1:1/p --protocol onvif --onvif-profile 'a b' query",
      "not a token" },
    { "--device http://127.0.0.1:1/p --protocol onvif --onvif-pan-range 50 goto 60 0",
      "outside -50..50" },
    { "--device tcp://127.0.0.1:1 --protocol pelco-d --max-rate 0 stop", "--max-rate wants" },
    { "--device tcp://127.0.0.1:1 --protocol pelco-d --max-rate 90:x stop",
      "--max-rate wants" },
    { "--device tcp://127.0.0.1:1 --protocol pelco-d --address 300 stop",
      "address 300 is not valid" },
  };
  for (size_t k = 0; k < sizeof refused / sizeof refused[0]; k++) {
    ck_assert_int_eq (run_ptz (out, sizeof out, refused[k].args), 2);
    ck_assert_msg (strstr (out, refused[k].says) != NULL, "%s: '%s'", refused[k].args, out);
  }
  char cmd[1200];
  snprintf (cmd, sizeof cmd, "%s --protocol visca --tcp 99999 >/dev/null 2>&1", sim_path);
  int st = system (cmd);
  ck_assert_int_eq (WEXITSTATUS (st), 2);
  /* --host: another loopback address is served and printed; others are refused. */
  snprintf (cmd, sizeof cmd, "%s --protocol visca --tcp 0 --host 127.0.0.3 --duration 0.2 "
      "--quiet 2>&1", sim_path);
  FILE *f = popen (cmd, "r");
  ck_assert_ptr_nonnull (f);
  size_t n = fread (out, 1, sizeof out - 1, f);
  out[n] = '\0';
  st = pclose (f);
  ck_assert_msg (WIFEXITED (st) && WEXITSTATUS (st) == 0 &&
      strncmp (out, "listening tcp 127.0.0.3:", 24) == 0, "--host 127.0.0.3: '%s'", out);
  snprintf (cmd, sizeof cmd, "%s --protocol visca --tcp 0 --host 10.0.0.1 2>&1", sim_path);
  f = popen (cmd, "r");
  ck_assert_ptr_nonnull (f);
  n = fread (out, 1, sizeof out - 1, f);
  out[n] = '\0';
  st = pclose (f);
  ck_assert_msg (WIFEXITED (st) && WEXITSTATUS (st) == 1 &&
      strstr (out, "not a 127.x.y.z address") != NULL, "--host 10.0.0.1: '%s'", out);
  /* --log on a symlink or a FIFO: refused (exit 2), the link's target untouched */
  char target[] = "/tmp/cs-ptu-sim-target-XXXXXX";
  int tfd = mkstemp (target);
  ck_assert_int_ge (tfd, 0);
  ck_assert_int_eq (write (tfd, "keep\n", 5), 5);
  close (tfd);
  char link[64], fifo[64];
  snprintf (link, sizeof link, "%s.lnk", target);
  snprintf (fifo, sizeof fifo, "%s.fifo", target);
  ck_assert_int_eq (symlink (target, link), 0);
  ck_assert_int_eq (mkfifo (fifo, 0600), 0);
  const char *bad_logs[] = { link, fifo };
  for (int k = 0; k < 2; k++) {
    snprintf (cmd, sizeof cmd, "%s --protocol pelco-d --tcp 0 --duration 1 --log %s "
        ">/dev/null 2>&1", sim_path, bad_logs[k]);
    st = system (cmd);
    ck_assert_msg (WEXITSTATUS (st) == 2, "--log %s: exit %d", bad_logs[k],
        WEXITSTATUS (st));
  }
  FILE *tf = fopen (target, "r");
  char kept[16] = "";
  ck_assert_ptr_nonnull (fgets (kept, sizeof kept, tf));
  fclose (tf);
  ck_assert_str_eq (kept, "keep\n");
  unlink (link);
  unlink (fifo);
  unlink (target);
}
END_TEST

/* Issue 15 item 7: a goto the protocol (or the given head range) cannot express is
 * refused with exit 2 and nothing is sent: the head stays where it is. */
START_TEST (test_tools_goto_out_of_range)
{
  Proc p;
  char logpath[] = "/tmp/cs-ptu-sim-log-XXXXXX";
  int lfd = mkstemp (logpath);
  ck_assert_int_ge (lfd, 0);
  close (lfd);
  sim_start (&p, "pelco-d", "--tcp", logpath);
  char args[256], out[2048];
  const char *bad[] = { "goto 400 100", "goto 1e308 0", "goto 0 100",
    "--tilt-range -60:60 goto 0 80", "--pan-range -10:10 goto 20 0" };
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    snprintf (args, sizeof args, "--device tcp://127.0.0.1:%d --protocol pelco-d %s",
        p.port, bad[k]);
    ck_assert_msg (run_ptz (out, sizeof out, args) == 2, "%s: %s", bad[k], out);
    ck_assert_msg (strstr (out, "refused") && strstr (out, "outside"), "%s: '%s'", bad[k],
        out);
  }
  snprintf (args, sizeof args, "--device tcp://127.0.0.1:%d --protocol pelco-d goto abc 0",
      p.port);
  ck_assert_int_eq (run_ptz (out, sizeof out, args), 2);
  ck_assert_msg (strstr (out, "'abc' is not a finite number"), "'%s'", out);
  /* nothing was sent: the head is still at home */
  usleep (300000);
  snprintf (args, sizeof args, "--device tcp://127.0.0.1:%d --protocol pelco-d query",
      p.port);
  ck_assert_int_eq (run_ptz (out, sizeof out, args), 0);
  double pan = 99, tilt = 99;
  ck_assert_msg (sscanf (out, "pan=%lf tilt=%lf", &pan, &tilt) == 2, "'%s'", out);
  ck_assert_msg (fabs (pan) < 0.01 && fabs (tilt) < 0.01, "head moved to %.2f,%.2f", pan,
      tilt);
  /* within range it goes */
  snprintf (args, sizeof args, "--device tcp://127.0.0.1:%d --protocol pelco-d "
      "--tilt-range -60:60 goto 170 -59", p.port);
  ck_assert_msg (run_ptz (out, sizeof out, args) == 0, "%s", out);
  char summary[256];
  sim_stop (&p, summary, sizeof summary);
  unlink (logpath);
}
END_TEST

int
main (void)
{
  const char *root = getenv ("CS_BUILD_ROOT");
  if (!root)
    return 77;
  snprintf (sim_path, sizeof sim_path, "%s/tools/colorservo-ptu-sim", root);
  snprintf (ptz_path, sizeof ptz_path, "%s/tools/colorservo-ptz", root);
  if (access (sim_path, X_OK) != 0 || access (ptz_path, X_OK) != 0)
    return 77;
  Suite *s = suite_create ("ptz-tools");
  TCase *tc = tcase_create ("tools");
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_tools_tcp_udp);
  tcase_add_test (tc, test_tools_errors);
  tcase_add_test (tc, test_tools_goto_out_of_range);
  suite_add_tcase (s, tc);
  SRunner *sr = srunner_create (s);
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
