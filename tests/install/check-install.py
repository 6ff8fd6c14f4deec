#!/usr/bin/python3
"""tests/install — `meson install --destdir` puts the reference, the man pages, the
examples, the plugin and the tools where users look for them, and the reference
names every field the elements post.

  check-install.py BUILD_DIR SOURCE_DIR PREFIX DATADIR BINDIR LIBDIR
"""
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

build, src, prefix, datadir, bindir, libdir = sys.argv[1:7]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def rel(*parts):
    return os.path.join(*[p.lstrip("/") for p in parts])


def message_fields():
    """{structure name: [fields]} for every gst_structure_new (NAME, "f", G_TYPE_…) in
    plugins/*.c, NAME a string or a #define of the plugins' headers."""
    defines = {}
    for h in glob.glob(os.path.join(src, "plugins", "*.h")):
        for m in re.finditer(r'#define\s+(\w+)\s+"([^"]+)"', open(h).read()):
            defines[m.group(1)] = m.group(2)
    out = {}
    for c in glob.glob(os.path.join(src, "plugins", "*.c")):
        text = open(c).read()
        for m in re.finditer(r'gst_structure_new\s*\(\s*("([^"]+)"|(\w+))\s*,(.*?)NULL\s*\)',
                             text, re.S):
            name = m.group(2) or defines.get(m.group(3))
            if not name:
                continue
            fields = re.findall(r'"([a-z0-9-]+)"\s*,\s*G_TYPE_', m.group(4))
            out.setdefault(name, set()).update(fields)
    return out


def main():
    with tempfile.TemporaryDirectory() as dest:
        p = subprocess.run(["meson", "install", "-C", build, "--destdir", dest,
                            "--no-rebuild", "--quiet"], capture_output=True, text=True)
        check(p.returncode == 0, "meson install failed: %s" % p.stderr.strip()[-400:])
        doc = os.path.join(dest, rel(prefix, datadir, "doc", "colorservo"))
        for f in ["README.md", "messages.md", "metas.md", "control-pad.md", "FORMAT.md",
                  "examples/track.py", "examples/track.c"]:
            path = os.path.join(doc, f)
            check(os.path.isfile(path) and os.path.getsize(path) > 200,
                  "missing or empty: share/doc/colorservo/%s" % f)
        tools = ["colorservo-learn", "colorservo-ptz", "colorservo-ptu-sim",
                 "colorservo-report"]
        man1 = os.path.join(dest, rel(prefix, datadir, "man", "man1"))
        for t in tools:
            exe = os.path.join(dest, rel(prefix, bindir, t))
            check(os.access(exe, os.X_OK), "tool not installed: %s" % t)
            page = os.path.join(man1, t + ".1")
            check(os.path.isfile(page), "no man page for %s" % t)
            if os.path.isfile(page):
                text = open(page).read()
                check(text.startswith(".TH %s 1" % t.upper()), "%s.1: no .TH header" % t)
                check("@" not in text, "%s.1: unsubstituted @...@" % t)
                if shutil.which("groff"):
                    g = subprocess.run(["groff", "-man", "-Tutf8", "-ww", "-z", page],
                                       capture_output=True, text=True)
                    check(g.returncode == 0 and not g.stderr.strip(),
                          "%s.1: groff says %s" % (t, g.stderr.strip()[:300]))
                check(os.path.join(prefix, datadir, "doc", "colorservo") in text,
                      "%s.1 does not point to the reference" % t)
        # every man page of the installed tree belongs to an installed tool
        for page in glob.glob(os.path.join(man1, "*.1")):
            check(os.path.basename(page)[:-2] in tools, "stray man page %s" % page)
        plugin = glob.glob(os.path.join(dest, rel(prefix, libdir, "gstreamer-1.0"),
                                        "libgstcolorservo.so"))
        check(len(plugin) == 1, "plugin not installed under %s/gstreamer-1.0" % libdir)

        # the reference names every message and every field the elements post
        ref = {f: open(os.path.join(doc, f)).read() if os.path.isfile(os.path.join(doc, f))
               else "" for f in ["messages.md", "metas.md", "control-pad.md"]}
        n = 0
        for name, fields in sorted(message_fields().items()):
            where = ("metas.md", "control-pad.md") if name.startswith("colorservo/") \
                else ("messages.md",)
            text = "".join(ref[w] for w in where)
            check("`%s`" % name in text, "%s does not document %s" % ("/".join(where), name))
            for f in sorted(fields):
                n += 1
                check("`%s`" % f in text, "%s: field %s of %s undocumented"
                      % ("/".join(where), f, name))
        check(n > 100, "only %d fields found in the sources: the scan is broken" % n)
        print("installed under %s; %d posted fields all documented" % (prefix, n))

        # gst-inspect's long descriptions point to the reference
        env = dict(os.environ, GST_PLUGIN_PATH=os.path.dirname(plugin[0]) if plugin else "")
        for e in ["colorclassify", "windowcrop", "targetservo", "pantiltsink", "pantiltsimsrc"]:
            p = subprocess.run(["gst-inspect-1.0", e], capture_output=True, text=True, env=env)
            desc = [l for l in p.stdout.splitlines() if l.strip().startswith("Description")]
            check(desc and os.path.join(prefix, datadir, "doc", "colorservo") in desc[0],
                  "gst-inspect %s: description does not point to the reference" % e)
            author = [l for l in p.stdout.splitlines() if l.strip().startswith("Author")]
            check(author and author[0].split(None, 1)[1].strip() == "colorservo developers",
                  "gst-inspect %s: author %s" % (e, author))
    if failures:
        print("%d failure(s)" % len(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
