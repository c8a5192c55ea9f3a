" psg models: partial-information safety games (see editors/README.md)
autocmd BufRead,BufNewFile *.psg setfiletype psg
