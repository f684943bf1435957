/// <reference types="vitest/config" />
import { defineConfig } from "vite";

// Everything the page needs is bundled (no CDN, no web fonts): lab networks are often offline.
export default defineConfig({
  base: "/",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    chunkSizeWarningLimit: 1000, // three.js alone is ~600 KB minified; fine on a LAN
    sourcemap: false,
  },
  server: {
    // `npm run dev` against a running server: MYOLIVE_SERVER=http://127.0.0.1:8080
    proxy: {
      "/api": process.env.MYOLIVE_SERVER ?? "http://127.0.0.1:8080",
      "/ws": { target: process.env.MYOLIVE_SERVER ?? "http://127.0.0.1:8080", ws: true },
    },
  },
  test: {
    include: ["test/**/*.test.ts", "test/**/*.test.mjs"],
    environment: "node",
  },
});
