" Vim syntax file (Vim and Neovim)
" Language:   psg models (.psg): partial-information safety games
" Reference:  docs/language.md
" Install:    see editors/README.md

if exists('b:current_syntax')
  finish
endif

let s:cpo_save = &cpo
set cpo&vim

syn case match
syn iskeyword @,48-57,_

" ------------------------------------------------------------------ comments
syn keyword psgTodo         contained TODO FIXME XXX NOTE
syn match   psgLineComment  "//.*$" contains=psgTodo,@Spell
syn region  psgBlockComment start="/\*" end="\*/" contains=psgTodo,@Spell
syn cluster psgComments     contains=psgLineComment,psgBlockComment

" ------------------------------------------------------------------ keywords
" Each reserved word is in exactly one `syn keyword` line between the markers.
" BEGIN KEYWORDS -- must equal psg::syntax::KEYWORDS (checked by tests/it/editors.rs)
syn keyword psgDeclaration  game        nextgroup=psgGameName     skipwhite skipnl skipempty
syn keyword psgDeclaration  enum        nextgroup=psgEnumName     skipwhite skipnl skipempty
syn keyword psgDeclaration  const       nextgroup=psgConstName    skipwhite skipnl skipempty
syn keyword psgDeclaration  input output nextgroup=psgVarName     skipwhite skipnl skipempty
syn keyword psgDeclaration  observe     nextgroup=psgObservedName skipwhite skipnl skipempty
syn keyword psgDeclaration  sensor      nextgroup=psgSensorName   skipwhite skipnl skipempty
syn keyword psgDeclaration  define      nextgroup=psgDefineName   skipwhite skipnl skipempty
syn keyword psgDeclaration  init hint
syn keyword psgDeclaration  system environment
syn keyword psgControl      allow when within free
syn keyword psgConditional  if then else
syn keyword psgSpec         always not eventually
syn keyword psgType         real int bool
syn keyword psgBoolean      true false
syn keyword psgConstant     never
syn keyword psgTurn         turn
" END KEYWORDS

" ------------------------------------------------------------------ declared names
syn match   psgGameName     "\h\w*" contained
syn match   psgEnumName     "\h\w*" contained nextgroup=psgEnumBody skipwhite skipnl skipempty
syn region  psgEnumBody     matchgroup=psgDelimiter start="{" end="}" contained contains=psgEnumMember,psgComma,@psgComments
syn match   psgEnumMember   "\h\w*" contained
syn match   psgComma        "," contained
syn match   psgConstName    "\h\w*" contained
syn match   psgVarName      "\h\w*" contained nextgroup=psgTypeColon skipwhite skipnl skipempty
syn match   psgTypeColon    ":" contained nextgroup=psgTypeName skipwhite skipnl skipempty
" an enum type name; real, int and bool fall through to psgType
syn match   psgTypeName     "\<\%(\%(real\|int\|bool\)\>\)\@!\h\w*" contained
syn match   psgObservedName "\h\w*" contained nextgroup=psgObserveComma,psgObserveMode skipwhite skipnl skipempty
" observe a, b always: a comma goes on to the next name
syn match   psgObserveComma "," contained nextgroup=psgObservedName skipwhite skipnl skipempty
" `always` / `never` in `observe x always` are values, not the `always not` spec
syn keyword psgObserveMode  always never contained
syn match   psgSensorName   "\h\w*" contained
syn match   psgDefineName   "\h\w*" contained

" ------------------------------------------------------------------ terms
syn match   psgNumber       "\<\d\+\>"
syn match   psgFloat        "\<\d\+\.\d\+\>"
" Move.right
syn match   psgQualifier    "\<\h\w*\ze\.\h"
syn match   psgDot          "\.\ze\h"
syn match   psgQualified    "\%(\<\h\w*\.\)\@<=\h\w*"
" abs(t), min(a, b), max(a, b): the built-in functions, where they are called
syn match   psgFunction     "\<\%(abs\|min\|max\)\ze\s*("
" x' : the next-state value
syn match   psgPrimed       "\<\h\w*'"
syn match   psgOperator     "<=>\|=>\|&&\|||\|==\|!=\|<=\|>=\|\.\.\|[<>!+*=%-]"
syn match   psgOperator     "/\@<!/[/*]\@!"
syn match   psgDelimiter    "[()[\]{}:,]"
" turn == system, turn != environment: values of turn, not declarations
syn match   psgPlayerCmp    "\%(==\|!=\)\s*\<\%(system\|environment\)\>" contains=psgPlayerOp,psgPlayer
syn match   psgPlayerOp     "==\|!=" contained
syn keyword psgPlayer       system environment contained

" Models are small: always parse from the start, so that a long block comment
" or a declaration spanning lines is never misread.
syn sync fromstart

" ------------------------------------------------------------------ links
hi def link psgTodo         Todo
hi def link psgLineComment  Comment
hi def link psgBlockComment Comment
hi def link psgDeclaration  Keyword
hi def link psgControl      Conditional
hi def link psgConditional  Conditional
hi def link psgSpec         Exception
hi def link psgType         Type
hi def link psgBoolean      Boolean
hi def link psgConstant     Constant
hi def link psgTurn         Constant
hi def link psgGameName     Identifier
hi def link psgEnumName     Typedef
hi def link psgEnumMember   Constant
hi def link psgComma        Delimiter
hi def link psgConstName    Constant
hi def link psgVarName      Identifier
hi def link psgTypeColon    Delimiter
hi def link psgTypeName     Type
hi def link psgObservedName Identifier
hi def link psgObserveMode  Constant
hi def link psgObserveComma Delimiter
hi def link psgSensorName   Identifier
hi def link psgDefineName   Function
hi def link psgNumber       Number
hi def link psgFloat        Float
hi def link psgQualifier    Type
hi def link psgDot          Delimiter
hi def link psgQualified    Constant
hi def link psgFunction     Function
hi def link psgPrimed       Special
hi def link psgOperator     Operator
hi def link psgDelimiter    Delimiter
hi def link psgPlayerOp     Operator
hi def link psgPlayer       Constant

let b:current_syntax = 'psg'

let &cpo = s:cpo_save
unlet s:cpo_save
