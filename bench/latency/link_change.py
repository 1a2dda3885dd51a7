#!/usr/bin/env python3
"""How long the H.264 bitrate took to follow a change of the link.

Reads the stream messages roomcast-latency --stream-log wrote (a line of
wall-clock ms and the message) and the times the link was lowered and lifted
(ms), and prints: the seconds from the drop to the first report of a rate
at most 90% of the lowered one ("adapted"), and from the lift to the first
report of the stream's full bitrate and frame rate again ("full quality"),
with the bitrates, frame rates, round trips and windows reported around
them. The rate is the bitrate times the share of the frame rate the stream
is held to (`max_fps`; under the floor bitrate the frame rate falls, and
under half of it the frames' `size` halves).

    bench/latency/link_change.py STREAM_LOG LOWERED_MS LIFTED_MS LOW_MBITS
"""
import json
import sys


def main():
    log, lowered, lifted, low = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
    reports = []
    with open(log) as f:
        for line in f:
            at, text = line.split(' ', 1)
            m = json.loads(text)
            if 'bitrate_kbps' in m:
                reports.append((int(at), m))
    if not reports:
        sys.exit('link_change: no stream messages with a bitrate')
    before = [m for at, m in reports if at < lowered]
    full = max(m['bitrate_kbps'] for m in before) if before else None
    fps = max((m.get('max_fps', 60) for m in before), default=60)
    rate = lambda m: m['bitrate_kbps'] * m.get('max_fps', fps) / fps
    adapted = next((at for at, m in reports if lowered <= at < lifted and rate(m) <= 0.9 * low * 1000), None)
    back = next((at for at, m in reports if at >= lifted and full and m['bitrate_kbps'] >= full
                 and m.get('max_fps', fps) >= fps), None)
    for at, m in reports:
        size = 'x'.join(str(v) for v in m['size']) if 'size' in m else '-'
        print(f"{(at - lowered) / 1000:7.1f} s  bitrate {m['bitrate_kbps']:5d} kbit/s  "
              f"max_fps {m.get('max_fps', fps):5.1f}  size {size:>9}  rtt {m['rtt_ms']:6.1f} ms  window {m['window']}")
    say = lambda t, since: 'never' if t is None else f'{(t - since) / 1000:.1f} s'
    print(f'full bitrate before: {full} kbit/s; link lowered to {low} Mbit/s: adapted after '
          f'{say(adapted, lowered)}; lifted: full bitrate again after {say(back, lifted)} '
          '(reports come once a second)')


if __name__ == '__main__':
    main()
