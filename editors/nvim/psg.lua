-- psg's language server in Neovim's built-in LSP client (Neovim 0.7 or later).
--
-- Diagnostics as you type (with the codes of docs/language.md), hover (K), go to
-- definition, references, rename, formatting (psg fmt), quick fixes, the outline,
-- semantic tokens (Neovim 0.9+) and completion (<C-x><C-o>), from `psg lsp`.
--
-- Install: put this file on your runtime path as lua/psg.lua (or dofile it) and, in
-- init.lua,
--
--   require("psg").setup()                          -- `psg` on $PATH
--   require("psg").setup({ cmd = { "/path/to/psg", "lsp" } })
--
-- See editors/README.md. With nvim-lspconfig you may instead register the same
-- command as a custom server; this file needs no plugin.
local M = {}

-- The directory of the nearest psg.toml, .git or the file's own directory.
local function root_dir(path)
  local dir = vim.fn.fnamemodify(path, ":p:h")
  local found = vim.fn.finddir(".git", dir .. ";")
  if found ~= "" then
    return vim.fn.fnamemodify(found, ":p:h:h")
  end
  return dir
end

function M.setup(opts)
  opts = opts or {}
  local cmd = opts.cmd or { "psg", "lsp" }
  local client_id = nil

  local function start(bufnr)
    local config = {
      name = "psg",
      cmd = cmd,
      root_dir = root_dir(vim.api.nvim_buf_get_name(bufnr)),
      on_attach = opts.on_attach,
      capabilities = opts.capabilities,
    }
    if vim.lsp.start then
      -- Neovim 0.8 and later: reuses a running client with the same name and root.
      vim.lsp.start(config, { bufnr = bufnr })
      return
    end
    -- Neovim 0.7: start one client and attach every psg buffer to it.
    if client_id == nil or vim.lsp.get_client_by_id(client_id) == nil then
      client_id = vim.lsp.start_client(config)
    end
    if client_id then
      vim.lsp.buf_attach_client(bufnr, client_id)
    end
  end

  local group = vim.api.nvim_create_augroup("psg_lsp", { clear = true })
  -- Detect .psg files (editors/vim's ftdetect does the same).
  vim.api.nvim_create_autocmd({ "BufRead", "BufNewFile" }, {
    group = group,
    pattern = "*.psg",
    callback = function(args)
      vim.bo[args.buf].filetype = "psg"
    end,
  })
  vim.api.nvim_create_autocmd("FileType", {
    group = group,
    pattern = "psg",
    callback = function(args)
      vim.bo[args.buf].omnifunc = "v:lua.vim.lsp.omnifunc"
      start(args.buf)
    end,
  })
end

return M
