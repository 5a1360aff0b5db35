# bash completion for smarticles (installed as
# share/bash-completion/completions/smarticles; or `source` this file).
# Completes the commands, each command's flags, the values of --format,
# --style, --page and --background, and
# file names: models (*.json) for the positional argument, the extension an
# output flag expects for its value.

_smarticles() {
    local cur prev words cword
    if declare -F _init_completion >/dev/null 2>&1; then
        _init_completion || return
    else
        cur=${COMP_WORDS[COMP_CWORD]}
        prev=${COMP_WORDS[COMP_CWORD-1]}
        words=("${COMP_WORDS[@]}")
        cword=$COMP_CWORD
    fi

    local global_flags="-q --quiet -v --verbose --help -h --version"
    local commands="render info mesh help"
    local model_flags="--max-depth --max-nodes"
    local render_flags="-o --output --png --pdf --features --threads --seed --res --lod --hidden --rough --style --page --margin --background --dpi --transparent --max-evals --time-limit --max-memory $model_flags"
    local mesh_flags="-o --output --format --res --threads --linear $model_flags"
    local info_flags="$model_flags"

    # The command: the first word that is not a flag.
    local command="" i
    for ((i = 1; i < cword; i++)); do
        case ${words[i]} in
            -*) ;;
            *) command=${words[i]}; break ;;
        esac
    done

    # Values of flags.
    case $prev in
        --png) _smarticles_files png; return ;;
        --pdf) _smarticles_files pdf; return ;;
        --features) _smarticles_files json; return ;;
        -o|--output)
            if [[ $command == mesh ]]; then _smarticles_files 'obj|ply'; else _smarticles_files svg; fi
            return ;;
        --format) COMPREPLY=($(compgen -W "obj ply" -- "$cur")); return ;;
        --style)
            # A preset or a style file.
            _smarticles_files json
            COMPREPLY+=($(compgen -W "outline hatched stippled shaded concept" -- "$cur"))
            return ;;
        --page) COMPREPLY=($(compgen -W "A3 A4 A5 Letter A3landscape A4landscape A5landscape Letterlandscape" -- "$cur")); return ;;
        --background) COMPREPLY=($(compgen -W "white black grey red green blue yellow cyan magenta orange" -- "$cur")); return ;;
        --threads|--seed|--res|--lod|--margin|--dpi|--max-evals|--time-limit|--max-memory|--max-depth|--max-nodes)
            COMPREPLY=(); return ;;
    esac

    case $command in
        "")
            if [[ $cur == -* ]]; then COMPREPLY=($(compgen -W "$global_flags" -- "$cur"))
            else COMPREPLY=($(compgen -W "$commands" -- "$cur")); fi ;;
        help) COMPREPLY=($(compgen -W "render info mesh" -- "$cur")) ;;
        render|info|mesh)
            local flags_var="${command}_flags"
            if [[ $cur == -* ]]; then
                COMPREPLY=($(compgen -W "${!flags_var} -q --quiet -v --verbose -h --help" -- "$cur"))
            else
                _smarticles_files json
            fi ;;
    esac
}

# File names ending in one of the '|'-separated extensions, and directories.
_smarticles_files() {
    if declare -F _filedir >/dev/null 2>&1; then
        _filedir "@($1)"
    else
        local IFS=$'\n' ext
        COMPREPLY=($(compgen -d -- "$cur"))
        for ext in ${1//|/$'\n'}; do
            COMPREPLY+=($(compgen -f -X "!*.$ext" -- "$cur"))
        done
    fi
}

complete -F _smarticles smarticles
