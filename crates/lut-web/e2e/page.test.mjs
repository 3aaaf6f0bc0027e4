// End-to-end test of the built page (scripts/build-web.sh) in Debian's headless Chromium,
// once on WebGL2 (SwiftShader through ANGLE, what wgpu falls back to without WebGPU) and once
// on WebGPU (SwiftShader's Vulkan): the corrected view is drawn (not a blank canvas), dragging
// the FOV slider changes it, the PNG download is the full canvas, and the page logs no console
// error.
//
//   node page.test.mjs [SITE_DIR] [SCREENSHOT_DIR]
//
// Prints "N passed, N failed" at the end and exits non-zero on any failure.
import { chromium } from "playwright-core";
import { PNG } from "pngjs";
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";

const site = path.resolve(process.argv[2] ?? "target/web");
const shots = path.resolve(process.argv[3] ?? "target/web-e2e");
const executablePath = process.env.CHROMIUM ?? "/usr/bin/chromium";
fs.mkdirSync(shots, { recursive: true });

const common = [
  "--headless", "--no-sandbox", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
];
const modes = [
  { name: "webgl2", backend: "Gl", args: [...common, "--disable-gpu"] },
  {
    name: "webgpu", backend: "BrowserWebGpu",
    args: [...common, "--enable-unsafe-webgpu", "--enable-unsafe-swiftshader",
      "--use-angle=swiftshader", "--enable-features=Vulkan", "--use-vulkan=swiftshader"],
  },
];

function startServer() {
  return new Promise((resolve, reject) => {
    const server = spawn("python3", ["-u", "-m", "http.server", "0", "--bind", "127.0.0.1",
      "--directory", site], { stdio: ["ignore", "pipe", "pipe"] });
    let seen = "";
    server.stdout.on("data", (d) => {
      seen += d;
      const m = seen.match(/port (\d+)/);
      if (m) resolve({ server, url: `http://127.0.0.1:${m[1]}/` });
    });
    server.on("exit", (code) => reject(new Error(`http.server exited with ${code}: ${seen}`)));
    setTimeout(() => reject(new Error("http.server did not start in 10 s")), 10000);
  });
}

function rectOf(text) {
  const [x, y, width, height] = text.split(",").map(Number);
  return { x, y, width, height };
}

// Decoded pixels of a screenshot of `clip`.
async function grab(page, clip) {
  const png = PNG.sync.read(await page.screenshot({ clip }));
  return png;
}

// Standard deviation of the luminance: 0 for a blank (one-colour) picture.
function spread(png) {
  let n = 0, sum = 0, sum2 = 0;
  for (let i = 0; i < png.data.length; i += 4) {
    const l = 0.299 * png.data[i] + 0.587 * png.data[i + 1] + 0.114 * png.data[i + 2];
    n++; sum += l; sum2 += l * l;
  }
  const mean = sum / n;
  return Math.sqrt(Math.max(0, sum2 / n - mean * mean));
}

function meanDifference(a, b) {
  let sum = 0;
  for (let i = 0; i < a.data.length; i++) sum += Math.abs(a.data[i] - b.data[i]);
  return sum / a.data.length;
}

async function waitFor(page, what, predicate, timeoutMs) {
  const start = Date.now();
  for (;;) {
    const value = await page.evaluate(predicate);
    if (value) return value;
    if (Date.now() - start > timeoutMs) throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}`);
    await page.waitForTimeout(100);
  }
}

async function runMode(url, mode, results) {
  const home = fs.mkdtempSync(path.join(os.tmpdir(), "lut-web-e2e-"));
  const errors = [];
  const check = (name, ok, detail) => {
    results.push({ name: `${mode.name}: ${name}`, ok, detail });
    console.log(`${ok ? "ok  " : "FAIL"} ${mode.name}: ${name}${detail ? ` (${detail})` : ""}`);
  };
  let browser;
  try {
    // Playwright gives each launch a fresh temporary profile (--user-data-dir).
    browser = await chromium.launch({
      executablePath,
      headless: true,
      args: mode.args,
      env: { ...process.env, HOME: home, XDG_CONFIG_HOME: path.join(home, "config"), XDG_CACHE_HOME: path.join(home, "cache") },
    });
    const page = await browser.newPage({ viewport: { width: 1400, height: 800 }, deviceScaleFactor: 1 });
    page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
    page.on("pageerror", (e) => errors.push(String(e)));
    const started = Date.now();
    await page.goto(url);
    await waitFor(page, "the view to be ready", () => document.body.dataset.ready === "1" && document.body.dataset.view, 60000);
    // A few frames for the GPU to draw.
    await page.waitForTimeout(500);
    const loadMs = Date.now() - started;
    const data = await page.evaluate(() => ({ ...document.body.dataset }));
    check("drawn by the expected backend", data.backend === mode.backend, `backend ${data.backend}, ready after ${loadMs} ms, table built in ${data.tableMs} ms`);
    check("no error shown in the page", data.error === "", data.error);
    const view = rectOf(data.view);
    const clip = { x: Math.ceil(view.x) + 1, y: Math.ceil(view.y) + 1, width: Math.floor(view.width) - 2, height: Math.floor(view.height) - 2 };
    const before = await grab(page, clip);
    const s = spread(before);
    check("the corrected view is not blank", s > 20, `luminance spread ${s.toFixed(1)}`);
    if (mode.name === "webgl2") {
      await page.screenshot({ path: path.join(shots, "page.png") });
    }

    const slider = rectOf(data.fovSlider);
    const y = slider.y + slider.height / 2;
    // The slider's handle sits at 72% of its 100-point rail for FOV 130 of 1..179: press on
    // it and drag it 40 points to the left, as a person would, a frame at a time.
    const x0 = slider.x + 70;
    await page.mouse.move(x0, y);
    await page.waitForTimeout(200);
    await page.mouse.down();
    await page.waitForTimeout(200);
    for (let k = 1; k <= 10; k++) {
      await page.mouse.move(x0 - 4 * k, y);
      await page.waitForTimeout(50);
    }
    await page.mouse.up();
    await page.mouse.move(5, 795);
    await page.waitForTimeout(500);
    const fov = Number(await page.evaluate(() => document.body.dataset.fov));
    check("the drag lowered the FOV", fov < 120, `FOV ${fov}`);
    const after = await grab(page, clip);
    const d = meanDifference(before, after);
    check("dragging the FOV slider changes the picture", d > 5, `mean difference ${d.toFixed(1)} levels`);
    const s2 = spread(after);
    check("the view is still drawn after the drag", s2 > 20, `luminance spread ${s2.toFixed(1)}`);

    // The download is lut-core's CPU path at the canvas' full size.
    const button = rectOf(await page.evaluate(() => document.body.dataset.download));
    const [download] = await Promise.all([
      page.waitForEvent("download", { timeout: 60000 }),
      page.mouse.click(button.x + button.width / 2, button.y + button.height / 2),
    ]);
    const png = PNG.sync.read(fs.readFileSync(await download.path()));
    check("the download is the full 960x560 canvas", png.width === 960 && png.height === 560,
      `${download.suggestedFilename()}: ${png.width}x${png.height}`);
    const s3 = spread(png);
    check("the download is a picture", s3 > 20, `luminance spread ${s3.toFixed(1)}`);
    check("no console errors", errors.length === 0, errors.join(" | "));
  } catch (e) {
    check("the page runs", false, String(e));
  } finally {
    await browser?.close();
    fs.rmSync(home, { recursive: true, force: true });
  }
}

const results = [];
const { server, url } = await startServer();
try {
  for (const mode of modes) await runMode(url, mode, results);
} finally {
  server.kill();
}
const failed = results.filter((r) => !r.ok).length;
console.log(`${results.length - failed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
