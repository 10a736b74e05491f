#!/usr/bin/env bash
# doc_links.sh SOURCE_DIR: every relative Markdown link of the repository's documents (README,
# DEVELOPERS, docs/, model cards, tools' READMEs, fixtures' READMEs) names a file or folder that
# exists (the anchor after '#' is not checked); web links and fenced code blocks are left alone.
src=$1
status=0
while IFS= read -r doc; do
  dir=$(dirname "$doc")
  # ](target) and ](target "title"); images too.
  while IFS= read -r target; do
    target=${target%%#*}
    target=${target%% *}
    [ -z "$target" ] && continue
    case "$target" in http://*|https://*|mailto:*) continue ;; esac
    if [ ! -e "$dir/$target" ]; then
      echo "broken link in ${doc#$src/}: $target"
      status=1
    fi
  done < <(awk '/^ *```/ { code = !code; next } !code' "$doc" | grep -o '\](\([^)]*\))' |
             sed 's/^](\(.*\))$/\1/')
done < <(find "$src" -name '*.md' -not -path '*/build*' -not -path '*/.venv/*' -not -path '*/out/*' \
  -not -path '*/.git/*')
[ $status -eq 0 ] && echo "doc links: all resolve"
exit $status
