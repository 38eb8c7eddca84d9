// ESLint for the viewer's TypeScript and its Playwright tests (`npm run lint`, `make lint-viewer`).
import js from '@eslint/js';
import tseslint from 'typescript-eslint';
import globals from 'globals';

export default tseslint.config(
  { ignores: ['dist/', 'src/wasm/', 'test-artifacts/', 'node_modules/'] },
  js.configs.recommended,
  ...tseslint.configs.recommended,
  { files: ['src/**/*.ts'], languageOptions: { globals: globals.browser } },
  // The tests run in Node and hand functions to the page (page.evaluate): both sets of globals.
  { files: ['tests/**/*.mjs'], languageOptions: { globals: { ...globals.node, ...globals.browser } } },
  { files: ['*.js', '*.ts'], languageOptions: { globals: globals.node } },
);
