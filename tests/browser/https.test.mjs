// The page over HTTPS and over plain HTTP, reached by a name that is not
// loopback's own (Chromium maps roomcast.test to 127.0.0.1), since localhost
// and 127.0.0.1 always count as secure contexts. Over HTTPS the page is a
// secure context with WebCodecs' VideoDecoder and says its link is
// encrypted; over HTTP it is neither and still shows frames (JPEG).

import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { launchBrowser, pageState, startServer, waitFor } from './harness.mjs';

let certDir;
let tlsServer;
let plainServer;
let browser;

before(async () => {
  certDir = fs.mkdtempSync(path.join(os.tmpdir(), 'roomcast-cert-'));
  execFileSync('openssl', ['req', '-x509', '-newkey', 'ec', '-pkeyopt', 'ec_paramgen_curve:prime256v1',
    '-nodes', '-keyout', path.join(certDir, 'key.pem'), '-out', path.join(certDir, 'cert.pem'),
    '-days', '2', '-subj', '/CN=roomcast.test', '-addext', 'subjectAltName=DNS:roomcast.test'],
  { stdio: 'ignore' });
  tlsServer = await startServer(['--tls-cert', path.join(certDir, 'cert.pem'),
    '--tls-key', path.join(certDir, 'key.pem')]);
  plainServer = await startServer();
  browser = await launchBrowser(['--host-resolver-rules=MAP roomcast.test 127.0.0.1',
    '--ignore-certificate-errors']);
});

after(async () => {
  await browser?.close();
  await tlsServer?.stop();
  await plainServer?.stop();
  if (certDir) fs.rmSync(certDir, { recursive: true, force: true });
});

// The server's editor link with roomcast.test for its host.
function linkAt(server) {
  const link = new URL(server.editor);
  link.hostname = 'roomcast.test';
  return link.href;
}

async function openAndWaitForFrames(url) {
  const context = await browser.newContext({ viewport: { width: 640, height: 360 } });
  const page = await context.newPage();
  await page.goto(url);
  await waitFor(async () => {
    const st = await pageState(page);
    return st && st.framesDrawn > 0;
  }, { timeoutMs: 30000, what: `frames on ${url}` });
  const seen = await page.evaluate(() => ({
    secure: window.isSecureContext,
    videoDecoder: typeof window.VideoDecoder,
    protocol: window.location.protocol,
    overlay: document.getElementById('overlay').innerText,
  }));
  await context.close();
  return seen;
}

test('over https the page is a secure context with VideoDecoder', { timeout: 90000 }, async () => {
  assert.match(tlsServer.editor, /^https:\/\//);
  const seen = await openAndWaitForFrames(linkAt(tlsServer));
  assert.equal(seen.protocol, 'https:');
  assert.equal(seen.secure, true);
  assert.equal(seen.videoDecoder, 'function');
  assert.match(seen.overlay, /encrypted \(TLS\)/);
});

test('over plain http the page is not a secure context and still works', { timeout: 90000 }, async () => {
  const seen = await openAndWaitForFrames(linkAt(plainServer));
  assert.equal(seen.protocol, 'http:');
  assert.equal(seen.secure, false);
  assert.equal(seen.videoDecoder, 'undefined');
  assert.match(seen.overlay, /not encrypted/);
});
