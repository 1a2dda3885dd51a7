#!/usr/bin/env python3
"""How long the H.264 bitrate took to follow a change of the link.

Reads the stream messages roomcast-latency --stream-log wrote (a line of
wall-clock ms and the message) and the times the link was lowered and lifted
(ms), and prints: the seconds from the drop to the first report of a bitrate
at most 90% of the lowered rate ("adapted"), and from the lift to the first
report of the stream's full bitrate again ("full quality"), with the
bitrates, round trips and windows reported around them.

    bench/link_change.py STREAM_LOG LOWERED_MS LIFTED_MS LOW_MBITS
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
    full = max(m['bitrate_kbps'] for at, m in reports if at < lowered) if any(
        at < lowered for at, _ in reports) else None
    adapted = next((at for at, m in reports if lowered <= at < lifted
                    and m['bitrate_kbps'] <= 0.9 * low * 1000), None)
    back = next((at for at, m in reports if at >= lifted and full and m['bitrate_kbps'] >= full), None)
    for at, m in reports:
        print(f"{(at - lowered) / 1000:7.1f} s  bitrate {m['bitrate_kbps']:5d} kbit/s  "
              f"rtt {m['rtt_ms']:6.1f} ms  window {m['window']}")
    say = lambda t, since: 'never' if t is None else f'{(t - since) / 1000:.1f} s'
    print(f'full bitrate before: {full} kbit/s; link lowered to {low} Mbit/s: adapted after '
          f'{say(adapted, lowered)}; lifted: full bitrate again after {say(back, lifted)} '
          '(reports come once a second)')


if __name__ == '__main__':
    main()
