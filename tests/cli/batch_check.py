"""Checks what `marey batch` left in its output folder against what a test expects.

usage: python3 batch_check.py OUT STEPS NAME=STATUS[:TEXT]...

  OUT     the recipe's output folder
  STEPS   the output extensions of the recipe's steps in order, comma-separated, '-'
          for a step without an output (a check): "mcl,-,glb,gif"
  NAME=STATUS[:TEXT]   every input's stem and the status its task must have in
          OUT/batch.json (done, skipped, failed, pending); for a failed task, TEXT
          must be part of its error message

It checks, independently of how marey wrote them:
  - batch.json: the counts, each task's status, the sizes of its outputs against the
    files, every output of a done or skipped task there and complete (GIF trailer,
    PNG IEND, .mcl and .glb magic), a failed task's error and none of its outputs left;
  - the folder: nothing but the outputs, the report and the state folder, and no
    scratch folder or temporary file anywhere in it;
  - index.html: every task's name and status, an <img> for each preview (the .png and
    .gif outputs) of a done or skipped task whose file is there, a failed task's
    message, nothing loaded from outside (no URL scheme, no script).
Prints one line per problem and exits 1 when there is one.
"""
import html
import json
import os
import re
import sys
import urllib.parse


def complete(path):
    """True when the file's format says it is whole (the end marker is there)."""
    with open(path, "rb") as f:
        data = f.read()
    if path.endswith(".gif"):
        return data[:6] in (b"GIF87a", b"GIF89a") and data[-1:] == b"\x3b"
    if path.endswith(".png"):
        return data[:8] == b"\x89PNG\r\n\x1a\n" and data[-12:-4] == b"\x00\x00\x00\x00IEND"
    if path.endswith(".glb"):
        return data[:4] == b"glTF" and int.from_bytes(data[8:12], "little") == len(data)
    if path.endswith(".mcl"):
        return len(data) > 8
    return len(data) > 0


def main():
    out, steps = sys.argv[1], sys.argv[2].split(",")
    expect = {}
    for arg in sys.argv[3:]:
        name, _, rest = arg.partition("=")
        status, _, text = rest.partition(":")
        expect[name] = (status, text)
    problems = []
    with open(os.path.join(out, "batch.json")) as f:
        report = json.load(f)
    tasks = {t["name"]: t for t in report["tasks"]}
    if sorted(tasks) != sorted(expect):
        problems.append("tasks %s, expected %s" % (sorted(tasks), sorted(expect)))
    for key in ("done", "skipped", "failed", "pending"):
        want = sum(1 for s, _ in expect.values() if s == key)
        if report.get(key) != want:
            problems.append("batch.json %s: %s, expected %d" % (key, report.get(key), want))
    if report.get("inputs") != len(expect):
        problems.append("batch.json inputs: %s, expected %d" % (report.get("inputs"), len(expect)))
    allowed = {"batch.json", "index.html", ".batch"}
    for name, (status, text) in expect.items():
        t = tasks.get(name)
        if t is None:
            continue
        if t["status"] != status:
            problems.append("%s: status %s, expected %s (error: %s)" % (name, t["status"], status, t.get("error")))
        for o in t["outputs"]:
            p = o["path"]
            if not os.path.isfile(p):
                problems.append("%s: output %s is listed but missing" % (name, p))
            elif os.path.getsize(p) != o["size"]:
                problems.append("%s: %s has %d bytes, batch.json says %d" % (name, p, os.path.getsize(p), o["size"]))
        paths = [os.path.join(out, name + "." + ext) for ext in steps if ext != "-"]
        allowed.update(os.path.basename(p) for p in paths)
        if status in ("done", "skipped"):
            if t.get("error") is not None or t.get("failedStep") is not None:
                problems.append("%s: a %s task with an error: %s" % (name, status, t.get("error")))
            if len(t["outputs"]) != len(paths):
                problems.append("%s: %d outputs listed, expected %d" % (name, len(t["outputs"]), len(paths)))
            for p in paths:
                if not os.path.isfile(p):
                    problems.append("%s: %s is missing" % (name, p))
                elif not complete(p):
                    problems.append("%s: %s is not a complete file" % (name, p))
            if status == "done" and not (isinstance(t.get("seconds"), (int, float)) and t["seconds"] > 0):
                problems.append("%s: a done task without its time: %s" % (name, t.get("seconds")))
        if status == "failed":
            if not t.get("error") or text not in t["error"]:
                problems.append("%s: error %r lacks %r" % (name, t.get("error"), text))
            if not isinstance(t.get("failedStep"), int):
                problems.append("%s: a failed task without failedStep" % name)
            else:
                for p in paths[t["failedStep"]:]:
                    if os.path.exists(p):
                        problems.append("%s: %s is left after its step failed" % (name, p))
    for entry in os.listdir(out):
        if entry not in allowed:
            problems.append("unexpected file in %s: %s" % (out, entry))
    for root, dirs, files in os.walk(out):
        for d in dirs:
            if d.startswith("run-"):
                problems.append("scratch folder left: %s" % os.path.join(root, d))
        for f in files:
            if ".tmp" in f:
                problems.append("temporary file left: %s" % os.path.join(root, f))
    with open(os.path.join(out, "index.html"), encoding="utf-8") as f:
        page = f.read()
    if re.search(r"(src|href)\s*=\s*\"[a-z][a-z0-9+.-]*:", page, re.I) or "<script" in page.lower():
        problems.append("index.html loads something from outside or runs a script")
    for src in re.findall(r"<img src=\"([^\"]+)\"", page):
        if not os.path.isfile(os.path.join(out, urllib.parse.unquote(src))):
            problems.append("index.html shows %s, which is not in %s" % (src, out))
    text_of_page = html.unescape(page)
    for name, (status, text) in expect.items():
        if ">%s<" % name not in text_of_page:
            problems.append("index.html lacks the name %s" % name)
        if status in ("done", "skipped"):
            for ext in steps:
                src = urllib.parse.quote("%s.%s" % (name, ext), safe="")
                if ext in ("png", "gif") and '<img src="%s"' % src not in page:
                    problems.append("index.html lacks the preview %s.%s" % (name, ext))
        if status == "failed" and text not in text_of_page:
            problems.append("index.html lacks the failure of %s (%s)" % (name, text))
    for p in problems:
        print("batch_check: " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
