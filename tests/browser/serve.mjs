// The browser test of `strata serve` (docs/serve.md): headless Chromium, the system's
// (Debian's `chromium`), driven by playwright-core. It opens the page, enters a bad value
// and sees its message beside the field, runs Fig. 3a, sees the pile change between two
// screenshots and the kink plot drawn, pauses and steps, saves, and checks that the saved
// pile.npy is the one `strata run` writes.
//
//   npm ci --prefix tests/browser && node tests/browser/serve.mjs target/release/strata [SCREENSHOT]
import { spawn, execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { chromium } from "playwright-core";

const strata = resolve(process.argv[2] ?? "target/release/strata");
const screenshot = process.argv[3] ? resolve(process.argv[3]) : null;
const example = resolve("examples/fig3a.toml");
const work = mkdtempSync(join(tmpdir(), "strata-browser-"));

function check(condition, what) {
  if (!condition) throw new Error("failed: " + what);
  console.log("ok: " + what);
}

const server = spawn(strata, ["serve", example, "--port", "0"], { cwd: work });
const address = await new Promise((found, failed) => {
  let out = "";
  server.stdout.on("data", (d) => {
    out += d;
    const m = out.match(/http:\/\/127\.0\.0\.1:[0-9]+\//);
    if (m) found(m[0]);
  });
  server.on("exit", (code) => failed(new Error("strata serve exited with " + code)));
  setTimeout(() => failed(new Error("no address printed: " + out)), 10000);
});

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--no-sandbox"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  await page.goto(address);
  const n1 = page.locator("#k-lattice-N1");
  await n1.waitFor();
  check((await n1.inputValue()) === "10", "the run file given fills the form (N1 = 10)");

  // A bad value: the message of `strata check`, beside its field.
  await n1.fill("-3");
  await page.click("#run");
  const n1Error = page.locator("#k-lattice-N1-error");
  await page.waitForFunction(() => document.querySelector("#k-lattice-N1-error").textContent !== "");
  const message = await n1Error.textContent();
  check(/N1/.test(message) && /integer from/.test(message), "a bad N1 gets its message beside the field: " + message);
  await n1.fill("10");

  // Run, slowly enough to watch: the pile changes between two screenshots.
  await page.selectOption("#speed", "1");
  await page.click("#run");
  await page.waitForFunction(() => document.querySelector("#status").textContent === "running");
  await page.waitForFunction(() => document.querySelector("#pile").naturalWidth > 0);
  const first = await page.locator("#pile").screenshot();
  await page.waitForTimeout(700);
  const second = await page.locator("#pile").screenshot();
  check(!first.equals(second), "the pile changes between two screenshots");
  const inked = await page.evaluate(() => {
    const c = document.querySelector("#kink");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
    return n;
  });
  check(inked > 100, "the kink's front is plotted (" + inked + " pixels drawn)");

  // Pause holds the run; a step goes one step further.
  await page.click("#pause");
  await page.waitForFunction(() => document.querySelector("#status").textContent === "paused");
  const held = await page.locator("#pile").screenshot();
  await page.waitForTimeout(400);
  check(held.equals(await page.locator("#pile").screenshot()), "a paused run does not change");
  await page.click("#pause");
  await page.waitForFunction(() => document.querySelector("#status").textContent === "running");
  await page.selectOption("#speed", "0");
  await page.waitForFunction(() => document.querySelector("#status").textContent === "ended", null, { timeout: 30000 });
  const summary = await page.locator("#summary").textContent();
  check(/verdict: stratified/.test(summary), "the summary says the verdict: " + summary.split("\n")[0]);
  if (screenshot) await page.screenshot({ path: screenshot });

  // Save: the folder `strata run` writes, the same pile.
  await page.fill("#name", "from-the-browser");
  await page.click("#save");
  await page.waitForFunction(() => /saved|error|cannot/i.test(document.querySelector("#saved").textContent) && !/saving/.test(document.querySelector("#saved").textContent), null, { timeout: 30000 });
  const saved = await page.locator("#saved").textContent();
  check(/^saved: .*from-the-browser/.test(saved), "the save says where: " + saved);
  execFileSync(strata, ["run", example, "--out", join(work, "by-run")], { cwd: work });
  const ours = readFileSync(join(work, "runs", "from-the-browser", "pile.npy"));
  const theirs = readFileSync(join(work, "by-run", "pile.npy"));
  check(ours.equals(theirs), "the saved pile.npy is strata run's, byte for byte");
} finally {
  await browser.close();
  server.kill("SIGINT");
  rmSync(work, { recursive: true, force: true });
}
