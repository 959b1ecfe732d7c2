// What the browser tests share: the address a `stereocell serve` or
// `stereocell live --serve` process prints, and Debian's chromium started
// headless (software WebGL) through playwright-core.
import { chromium } from 'playwright-core';

// Resolves with the http://127.0.0.1:PORT/ address `proc` prints on
// stdout; rejects if it exits first or prints none in 20 s.
export function printedAddress(proc, name, stderr) {
  return new Promise((resolve, reject) => {
    let out = '';
    proc.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) resolve(m[0]);
    });
    proc.on('exit', (code) => reject(new Error(`${name} exited ${code}: ${stderr()}`)));
    setTimeout(() => reject(new Error(`${name} printed no address`)), 20000);
  });
}

// A headless chromium with its profile in `profile` (CHROMIUM overrides
// /usr/bin/chromium).
export function openChromium(profile) {
  return chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
    viewport: { width: 1400, height: 1300 },
  });
}
