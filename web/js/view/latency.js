// Input-to-frame latency: a frame whose header reports a newer input seq than
// any before is the first to show that input, so the time since the input
// was sent is its latency.

export class LatencyMeter {
  // takeSendTime(seq): when input seq was sent (Connection.takeSendTime).
  constructor(takeSendTime) {
    this.takeSendTime_ = takeSendTime;
    this.lastSeq_ = 0;
  }

  // A new socket: its frames report seqs afresh.
  reset() {
    this.lastSeq_ = 0;
  }

  // The latency in ms that a frame reporting `seq` shows, or undefined.
  measure(seq) {
    if (seq <= this.lastSeq_) return undefined;
    this.lastSeq_ = seq;
    const sentAt = this.takeSendTime_(seq);
    return sentAt === undefined ? undefined : performance.now() - sentAt;
  }
}
