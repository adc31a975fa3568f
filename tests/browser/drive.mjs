// Drive a page in headless Chromium with puppeteer-core (a real browser, WebGL2 through
// SwiftShader): node drive.mjs PUPPETEER_MODULE CHROMIUM URL STEPS_JSON OUT_JSON
// Waits for `window[READY]` to be truthy (or a page error), runs the steps in order and writes
// {results: [...], console: [{type, text}], pageErrors: [...], requests: [...]} to OUT_JSON.
// Steps: {"eval": "js expression"} -> its value; {"canvas": "#id"} -> that canvas as a PNG data
// URL; {"key": "+"}; {"drag": ["#id", x0, y0, x1, y1]} (canvas pixels);
// {"screenshot": "path.png"}; {"wait": "js expression"} until truthy (within "timeout" ms,
// default 120000).
import fs from "node:fs";

const [moduleUrl, chromium, url, stepsJson, outPath] = process.argv.slice(2);
const puppeteer = (await import(moduleUrl)).default;
const steps = JSON.parse(stepsJson);
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ["--no-sandbox", "--disable-dev-shm-usage", "--use-gl=angle", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--allow-file-access-from-files", "--disable-gpu-sandbox",
         "--no-first-run", "--no-default-browser-check"],
});
const out = { results: [], console: [], pageErrors: [], requests: [] };
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1000, deviceScaleFactor: 1 });
  page.on("console", (m) => out.console.push({ type: m.type(), text: m.text() }));
  page.on("pageerror", (e) => out.pageErrors.push(String(e)));
  page.on("request", (r) => out.requests.push(r.url().slice(0, 200)));
  await page.goto(url, { waitUntil: "load", timeout: 120000 });
  for (const step of steps) {
    if (step.eval !== undefined) {
      out.results.push(await page.evaluate(step.eval));
    } else if (step.wait !== undefined) {
      await page.waitForFunction(step.wait, { timeout: step.timeout || 120000, polling: 100 });
      out.results.push(true);
    } else if (step.canvas !== undefined) {
      out.results.push(await page.evaluate((sel) => document.querySelector(sel).toDataURL("image/png"), step.canvas));
    } else if (step.key !== undefined) {
      await page.keyboard.press(step.key);
      out.results.push(true);
    } else if (step.drag !== undefined) {
      const [sel, x0, y0, x1, y1] = step.drag;
      const box = await (await page.$(sel)).boundingBox();
      await page.mouse.move(box.x + x0, box.y + y0);
      await page.mouse.down();
      for (let i = 1; i <= 8; ++i)
        await page.mouse.move(box.x + x0 + (x1 - x0) * i / 8, box.y + y0 + (y1 - y0) * i / 8);
      await page.mouse.up();
      out.results.push(true);
    } else if (step.screenshot !== undefined) {
      await page.screenshot({ path: step.screenshot, fullPage: true });
      out.results.push(step.screenshot);
    } else {
      throw new Error("unknown step " + JSON.stringify(step));
    }
  }
} catch (e) {
  out.failure = String(e && e.stack || e);
} finally {
  await browser.close();
}
fs.writeFileSync(outPath, JSON.stringify(out));
