import { defineConfig } from 'vite';

// Relative asset paths: vantaged serves dist/ at / (--http-static-dir), and
// the files also work from any prefix. No external URLs are referenced.
export default defineConfig({
  base: './',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    chunkSizeWarningLimit: 2000,
    sourcemap: false,
    rollupOptions: {
      output: {
        // MapLibre's worker is an .mjs asset; a module worker must come with
        // a JavaScript media type, and every static file server maps .js.
        assetFileNames: (info) =>
          (info.names?.[0] ?? '').endsWith('.mjs') ? 'assets/[name]-[hash].js' : 'assets/[name]-[hash][extname]',
      },
    },
  },
  test: { environment: 'node', include: ['tests/unit/**/*.test.ts'] },
});
