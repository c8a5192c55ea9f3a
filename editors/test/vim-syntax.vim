" Checks editors/vim in Vim or Neovim, headless:
"   vim  -N -u NONE -i NONE -n -es --cmd 'set rtp^=editors/vim' -S editors/test/vim-syntax.vim FILES
"   nvim --headless -u NONE -i NONE -n --cmd 'set rtp^=editors/vim' -S editors/test/vim-syntax.vim FILES
" Results go to $PSG_VIM_OUT (one line per check, last `vim: N passed, M failed`);
" the exit code is non-zero when a check fails.
"
" For every file: the filetype is detected, the syntax and ftplugin load, every
" keyword (the BEGIN/END KEYWORDS list of syntax/psg.vim) outside comments gets
" a keyword group and no other word does. Then the expectations below: the end
" of a file's path, a pattern whose match start (use \zs) is checked, and the
" syntax group expected there ('' for none).

let s:expect = [
      \ ['fixtures/room.psg', 'game \zsroom', 'psgGameName'],
      \ ['fixtures/room.psg', '^\zsgame', 'psgDeclaration'],
      \ ['fixtures/room.psg', 'enum \zsMove', 'psgEnumName'],
      \ ['fixtures/room.psg', '{ \zsright,', 'psgEnumMember'],
      \ ['fixtures/room.psg', 'input \zsx:', 'psgVarName'],
      \ ['fixtures/room.psg', 'input x\zs:', 'psgTypeColon'],
      \ ['fixtures/room.psg', 'input x: \zsreal', 'psgType'],
      \ ['fixtures/room.psg', 'output u: \zsMove', 'psgTypeName'],
      \ ['fixtures/room.psg', 'observe \zsx always', 'psgObservedName'],
      \ ['fixtures/room.psg', 'observe x \zsalways', 'psgObserveMode'],
      \ ['fixtures/room.psg', 'observe y \zsnever', 'psgObserveMode'],
      \ ['fixtures/room.psg', '^\zsinit', 'psgDeclaration'],
      \ ['fixtures/room.psg', '^\zsenvironment {', 'psgDeclaration'],
      \ ['fixtures/room.psg', 'when u == right: \zsx''', 'psgPrimed'],
      \ ['fixtures/room.psg', '^  \zswhen', 'psgControl'],
      \ ['fixtures/room.psg', '\zs1\.5', 'psgFloat'],
      \ ['fixtures/room.psg', '== \zs4', 'psgNumber'],
      \ ['fixtures/room.psg', '\zs&&', 'psgOperator'],
      \ ['fixtures/room.psg', '^\zsalways not', 'psgSpec'],
      \ ['fixtures/room.psg', '^always \zsnot', 'psgSpec'],
      \ ['fixtures/all-constructs.psg', '^\zseventually', 'psgSpec'],
      \ ['fixtures/room.psg', '^\zs// A robot', 'psgLineComment'],
      \ ['fixtures/all-constructs.psg', '^\zs/\* Every', 'psgBlockComment'],
      \ ['fixtures/all-constructs.psg', 'const \zswall', 'psgConstName'],
      \ ['fixtures/all-constructs.psg', 'wall \zs/ 2', 'psgOperator'],
      \ ['fixtures/all-constructs.psg', 'int\zs\[0', 'psgDelimiter'],
      \ ['fixtures/all-constructs.psg', '\[0\zs\.\.4', 'psgOperator'],
      \ ['fixtures/all-constructs.psg', 'input light: \zsColour', 'psgTypeName'],
      \ ['fixtures/all-constructs.psg', 'input door_open: \zsbool', 'psgType'],
      \ ['fixtures/all-constructs.psg', 'observe xo \zswhen', 'psgControl'],
      \ ['fixtures/all-constructs.psg', 'observe \zscell, light', 'psgObservedName'],
      \ ['fixtures/all-constructs.psg', 'observe cell\zs, light', 'psgObserveComma'],
      \ ['fixtures/all-constructs.psg', 'observe cell, \zslight', 'psgObservedName'],
      \ ['fixtures/all-constructs.psg', 'observe cell, light \zsalways', 'psgObserveMode'],
      \ ['fixtures/all-constructs.psg', 'near = \zsabs(', 'psgFunction'],
      \ ['fixtures/all-constructs.psg', '&& \zsmin(x, y)', 'psgFunction'],
      \ ['fixtures/all-constructs.psg', 'x - 2 && \zsfree xo', 'psgControl'],
      \ ['fixtures/all-constructs.psg', 'cell \zs% 2', 'psgOperator'],
      \ ['fixtures/all-constructs.psg', 'sensor \zshigh', 'psgSensorName'],
      \ ['fixtures/all-constructs.psg', 'y <= 1 \zswhen', 'psgControl'],
      \ ['fixtures/all-constructs.psg', 'define \zshit', 'psgDefineName'],
      \ ['fixtures/all-constructs.psg', '== \zsColour\.red', 'psgQualifier'],
      \ ['fixtures/all-constructs.psg', '== Colour\.\zsred', 'psgQualified'],
      \ ['fixtures/all-constructs.psg', '(\zsif x', 'psgConditional'],
      \ ['fixtures/all-constructs.psg', 'then x \zselse', 'psgConditional'],
      \ ['fixtures/all-constructs.psg', '\zs<=> light', 'psgOperator'],
      \ ['fixtures/all-constructs.psg', '\zs=> steps', 'psgOperator'],
      \ ['fixtures/all-constructs.psg', '\zstrue$', 'psgBoolean'],
      \ ['fixtures/all-constructs.psg', 'init \zsturn == system', 'psgTurn'],
      \ ['fixtures/all-constructs.psg', 'init turn == \zssystem', 'psgPlayer'],
      \ ['fixtures/all-constructs.psg', 'init turn \zs== system', 'psgPlayerOp'],
      \ ['fixtures/all-constructs.psg', 'not turn == \zsenvironment', 'psgPlayer'],
      \ ['fixtures/all-constructs.psg', 'not turn != \zssystem', 'psgPlayer'],
      \ ['fixtures/all-constructs.psg', '^\zssystem {', 'psgDeclaration'],
      \ ['fixtures/all-constructs.psg', '^  \zsallow', 'psgControl'],
      \ ['fixtures/all-constructs.psg', '-x \zs>= span', 'psgOperator'],
      \ ['fixtures/all-constructs.psg', '\zsdoor_open'' <=>', 'psgPrimed'],
      \ ['fixtures/all-constructs.psg', '- \zs-x', 'psgOperator'],
      \ ['fixtures/plain-environment.psg', '^\zsenvironment (', 'psgDeclaration'],
      \ ['fixtures/plain-environment.psg', '\zsfar'' =>', 'psgPrimed'],
      \ ['fixtures/plain-environment.psg', 'input b: \zsbool', 'psgType'],
      \ ['fixtures/plain-environment.psg', 'output go: \zsGo', 'psgTypeName'],
      \ ['fixtures/layout.psg', 'input \zsalways_on', 'psgVarName'],
      \ ['fixtures/layout.psg', 'input \zsnotice', 'psgVarName'],
      \ ['fixtures/layout.psg', 'input notice: \zsint', 'psgType'],
      \ ['fixtures/layout.psg', 'input \zsint_val', 'psgVarName'],
      \ ['fixtures/layout.psg', 'observe \zsalways_on always', 'psgObservedName'],
      \ ['fixtures/layout.psg', 'observe always_on \zsalways', 'psgObserveMode'],
      \ ['fixtures/layout.psg', '^  \zsiffy >= 0', ''],
      \ ['fixtures/layout.psg', 'enum Mode\zs{', 'psgDelimiter'],
      \ ['fixtures/layout.psg', 'enum Mode{\zsidle', 'psgEnumMember'],
      \ ['fixtures/layout.psg', '^  \zsnorth', 'psgEnumMember'],
      \ ['fixtures/layout.psg', 'north,   \zs//', 'psgLineComment'],
      \ ['fixtures/layout.psg', 'game layout \zs/\*', 'psgBlockComment'],
      \ ['fixtures/layout.psg', '(\zsgame enum input', 'psgBlockComment'],
      \ ['fixtures/layout.psg', 'turnout\zs>=kk', 'psgOperator'],
      \ ['fixtures/layout.psg', '/\* \zs\* / \*/', 'psgBlockComment'],
      \ ]

let s:results = []
let s:passed = 0
let s:failed = 0

function! s:Ok(name) abort
  let s:passed += 1
  call add(s:results, 'ok      ' . a:name)
endfunction

function! s:Fail(name, problems) abort
  let s:failed += 1
  call add(s:results, 'FAILED  ' . a:name)
  for l:p in a:problems
    call add(s:results, '        ' . l:p)
  endfor
endfunction

" Opens a file once: re-editing the current buffer (:edit!) would leave Vim's
" cached syntax state of the reloaded lines stale.
function! s:Open(path) abort
  if fnamemodify(bufname('%'), ':p') !=# fnamemodify(a:path, ':p')
    execute 'silent edit ' . fnameescape(a:path)
  endif
endfunction

function! s:Group(lnum, col) abort
  return synIDattr(synID(a:lnum, a:col, 1), 'name')
endfunction

" The reserved words: the `syn keyword` lines between the markers.
function! s:Keywords() abort
  let l:file = ''
  for l:dir in split(&runtimepath, ',')
    if filereadable(l:dir . '/syntax/psg.vim')
      let l:file = l:dir . '/syntax/psg.vim'
      break
    endif
  endfor
  let l:words = {}
  let l:on = 0
  for l:line in readfile(l:file)
    if l:line =~# '^" BEGIN KEYWORDS'
      let l:on = 1
    elseif l:line =~# '^" END KEYWORDS'
      let l:on = 0
    elseif l:on && l:line =~# '^syn\%[tax] keyword '
      for l:w in split(l:line)[3:]
        if l:w =~# '^\l\+$' && index(['contained', 'skipwhite', 'skipnl', 'skipempty', 'transparent', 'display'], l:w) < 0
          let l:words[l:w] = 1
        endif
      endfor
    endif
  endfor
  return l:words
endfunction

let s:keyword_groups = ['psgDeclaration', 'psgControl', 'psgConditional', 'psgSpec',
      \ 'psgType', 'psgBoolean', 'psgConstant', 'psgTurn', 'psgObserveMode', 'psgPlayer']

function! s:CheckFile(path, keywords) abort
  let l:name = fnamemodify(a:path, ':.')
  call s:Open(a:path)
  let l:problems = []
  if &filetype !=# 'psg'
    call add(l:problems, 'filetype is "' . &filetype . '"')
  endif
  if get(b:, 'current_syntax', '') !=# 'psg'
    call add(l:problems, 'syntax/psg.vim not loaded')
  endif
  if &commentstring !=# '// %s'
    call add(l:problems, 'commentstring is "' . &commentstring . '"')
  endif
  for l:lnum in range(1, line('$'))
    let l:text = getline(l:lnum)
    let l:start = 0
    while 1
      let l:m = matchstrpos(l:text, '\<\h\w*\>', l:start)
      if l:m[1] < 0
        break
      endif
      let l:start = l:m[2]
      let l:group = s:Group(l:lnum, l:m[1] + 1)
      if l:group =~# 'Comment\|Todo'
        continue
      endif
      let l:is_kw_group = index(s:keyword_groups, l:group) >= 0
      if has_key(a:keywords, l:m[0]) && !l:is_kw_group
        call add(l:problems, printf('%d:%d keyword "%s" has group "%s"', l:lnum, l:m[1] + 1, l:m[0], l:group))
      elseif !has_key(a:keywords, l:m[0]) && l:is_kw_group
        call add(l:problems, printf('%d:%d name "%s" has keyword group "%s"', l:lnum, l:m[1] + 1, l:m[0], l:group))
      endif
    endwhile
  endfor
  if empty(l:problems)
    call s:Ok('vim ' . l:name)
  else
    call s:Fail('vim ' . l:name, l:problems)
  endif
endfunction

function! s:CheckExpectation(path, pattern, want) abort
  let l:name = printf('vim %s /%s/ is %s', fnamemodify(a:path, ':.'), a:pattern, a:want ==# '' ? '(no group)' : a:want)
  call s:Open(a:path)
  call cursor(1, 1)
  let l:pos = searchpos(a:pattern, 'cW')
  if l:pos[0] == 0
    call s:Fail(l:name, ['pattern not found'])
    return
  endif
  let l:got = s:Group(l:pos[0], l:pos[1])
  if l:got ==# a:want
    call s:Ok(l:name)
  else
    call s:Fail(l:name, [printf('line %d column %d has group "%s"', l:pos[0], l:pos[1], l:got)])
  endif
endfunction

function! s:Main() abort
  filetype plugin on
  syntax on
  " the first file was loaded before filetype detection was on
  silent! %bwipeout!
  let l:files = argv()
  if empty(l:files)
    call s:Fail('vim', ['no files given'])
    return
  endif
  let l:keywords = s:Keywords()
  if len(l:keywords) == 0
    call s:Fail('vim keyword list', ['no keywords between the markers of syntax/psg.vim'])
  endif
  let l:seen = {}
  for l:f in l:files
    call s:CheckFile(l:f, l:keywords)
    let l:full = fnamemodify(l:f, ':p')
    for [l:key, l:pattern, l:want] in s:expect
      if l:full[-len(l:key) - 1 :] ==# '/' . l:key
        let l:seen[l:key] = 1
        call s:CheckExpectation(l:f, l:pattern, l:want)
      endif
    endfor
  endfor
  for l:key in uniq(sort(map(copy(s:expect), 'v:val[0]')))
    if !has_key(l:seen, l:key)
      call s:Fail('vim expectations for ' . l:key, ['not among the files given'])
    endif
  endfor
endfunction

try
  call s:Main()
catch
  call s:Fail('vim', [v:exception . ' at ' . v:throwpoint])
endtry
call add(s:results, printf('vim: %d passed, %d failed', s:passed, s:failed))
let s:out = empty($PSG_VIM_OUT) ? '/dev/stdout' : $PSG_VIM_OUT
call writefile(s:results, s:out)
if s:failed
  cquit!
endif
qall!
