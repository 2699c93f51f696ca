#!/usr/bin/env python3
"""Each stage's own peak resident memory and seconds, for a worldsmith command.

    python3 bench/stage_memory.py build/worldsmith build SPEC -o DIR

Runs the command with --log-format json, follows the stages in its log and
reads the process's VmRSS every 0.1 s. The log's peak_memory_mib is the peak
so far, which hides a stage that holds less than one before it; this gives
each stage's own. It also gives each stage's CPU seconds (user + system,
read at the same times), so a stage that keeps one core busy shows as CPU
about equal to its wall time. Time between stages is listed as "after
<stage>"; the last line is the whole run's wall time and peak (VmHWM, the
kernel's own).
"""
import json
import os
import subprocess
import sys
import threading
import time


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    proc = subprocess.Popen(sys.argv[1:] + ["--log-format", "json"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    started = time.monotonic()
    stage = ["start"]
    peak, order, seconds = {}, [], {}
    hwm = [0]
    cpu = {}  # stage -> CPU seconds spent while it was the current one
    tick = os.sysconf("SC_CLK_TCK")

    def cpu_seconds():
        with open(f"/proc/{proc.pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / tick  # utime, stime

    def sample():
        last = 0.0
        while proc.poll() is None:
            try:
                now = cpu_seconds()
                cpu[stage[0]] = cpu.get(stage[0], 0.0) + now - last
                last = now
                with open(f"/proc/{proc.pid}/status") as status:
                    for line in status:
                        if line.startswith("VmHWM:"):
                            hwm[0] = max(hwm[0], int(line.split()[1]))
                        if line.startswith("VmRSS:"):
                            kib = int(line.split()[1])
                            if stage[0] not in peak:
                                peak[stage[0]] = 0
                                order.append(stage[0])
                            peak[stage[0]] = max(peak[stage[0]], kib)
            except OSError:
                pass
            time.sleep(0.1)

    sampler = threading.Thread(target=sample)
    sampler.start()
    for line in proc.stderr:
        try:
            event = json.loads(line)
        except ValueError:
            continue
        if event.get("event") == "stage_begin":
            stage[0] = event["stage"]
        elif event.get("event") == "stage_end":
            seconds[event["stage"]] = event.get("seconds", 0.0)
            stage[0] = "after " + event["stage"]
    proc.wait()
    sampler.join()
    for s in order:
        print(f"{s:32} {peak[s] / 1024:8.0f} MiB {seconds.get(s, 0.0):8.1f} s {cpu.get(s, 0.0):8.1f} s cpu")
    print(f"{'whole run':32} {hwm[0] / 1024:8.0f} MiB {time.monotonic() - started:8.1f} s (peak {hwm[0]} kB)")
    sys.exit(proc.returncode)


if __name__ == "__main__":
    main()
