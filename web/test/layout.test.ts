// The folders' import rules: the live page (src/app) and the review page (src/review) never
// import each other; what both need lives outside them (src/shared, src/workbench, src/data,
// …), and nothing outside the pages imports a page (only src/main.ts picks one). Imports are
// read with TypeScript's own scanner (static, type-only, re-exports and dynamic import()).
import ts from "typescript";
import { describe, expect, it } from "vitest";

/** Every source file's text, by its path under src ("app/live-page.ts"). */
const SOURCES: Record<string, string> = Object.fromEntries(
  Object.entries(import.meta.glob<string>("../src/**/*.{ts,tsx,mts}", { query: "?raw", import: "default", eager: true }))
    .map(([path, text]) => [path.replace(/^\.\.\/src\//, ""), text]));

const PAGES = ["app", "review"];

/** The path under src a relative specifier of `file` points to (null: a package, or outside src). */
function resolveUnderSrc(file: string, spec: string): string | null {
  if (!spec.startsWith(".")) return null;
  const parts = file.split("/").slice(0, -1);
  for (const p of spec.split("/")) {
    if (p === "..") {
      if (parts.length === 0) return null;
      parts.pop();
    } else if (p !== "." && p !== "") parts.push(p);
  }
  return parts.join("/");
}

const folderOf = (path: string) => (path.includes("/") ? path.split("/")[0] : "");

/** Every import of a source as [specifier, the src folder it points into or null]. */
function imports(file: string): [string, string | null][] {
  return ts.preProcessFile(SOURCES[file], true, true).importedFiles.map((f) => {
    const target = resolveUnderSrc(file, f.fileName);
    return [f.fileName, target === null ? null : folderOf(target)];
  });
}

/** "app/x.ts imports ../review/y.js" for each import of `files` into a folder `banned` names for it. */
function violations(files: string[], banned: (from: string) => string[]): string[] {
  const found: string[] = [];
  for (const file of files)
    for (const [spec, folder] of imports(file))
      if (folder !== null && banned(folderOf(file)).includes(folder)) found.push(`${file} imports ${spec}`);
  return found;
}

describe("source layout", () => {
  const files = Object.keys(SOURCES);
  const pageFiles = files.filter((f) => PAGES.includes(folderOf(f)));

  it("reads the pages' imports (the check is not vacuous)", () => {
    expect(pageFiles.filter((f) => folderOf(f) === "app").length).toBeGreaterThan(3);
    expect(pageFiles.filter((f) => folderOf(f) === "review").length).toBeGreaterThan(3);
    const live = imports("app/live-page.ts");
    expect(live).toContainEqual(["../shared/page-chrome.js", "shared"]);
    expect(live).toContainEqual(["./live-stream.js", "app"]);
    expect(imports("main.ts")).toContainEqual(["./review/review-page.js", "review"]);
  });

  it("src/app (the live page) imports nothing from src/review, and src/review nothing from src/app", () => {
    expect(violations(pageFiles, (from) => PAGES.filter((p) => p !== from))).toEqual([]);
  });

  it("modules outside the pages import neither page (only src/main.ts picks one)", () => {
    const others = files.filter((f) => !PAGES.includes(folderOf(f)) && f !== "main.ts");
    expect(others.length).toBeGreaterThan(10);
    expect(violations(others, () => PAGES)).toEqual([]);
  });
});
