// What Node 20 has and Debian's Node 18 lacks, for the tests that run the
// page's modules in Node: node18.sh loads it first (node --import).
if (typeof globalThis.CustomEvent === 'undefined') {
  globalThis.CustomEvent = class CustomEvent extends Event {
    constructor(type, init = {}) {
      super(type, init);
      this.detail = init.detail ?? null;
    }
  };
}
