import { defineConfig } from 'vite';

// Relative base: `rigkit view` serves the dist at the root, the tests from anywhere.
export default defineConfig({
  base: './',
  build: { outDir: 'dist', emptyOutDir: true, target: 'es2022', chunkSizeWarningLimit: 2000 },
});
