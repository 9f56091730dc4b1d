import { defineConfig } from 'vite';

// Relative asset paths: vantaged serves dist/ at / (--http-static-dir), and
// the files also work from any prefix. No external URLs are referenced.
export default defineConfig({
  base: './',
  build: { outDir: 'dist', emptyOutDir: true, chunkSizeWarningLimit: 2000, sourcemap: false },
  test: { environment: 'node', include: ['tests/unit/**/*.test.ts'] },
});
