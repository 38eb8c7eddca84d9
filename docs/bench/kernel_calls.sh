#!/bin/sh
# sh docs/bench/kernel_calls.sh BIN [PATTERN]: for each symbol matching PATTERN (default: the skin
# SIMD kernels), its size, instruction count, vector arithmetic count (add/sub/mul/div/sqrt ps),
# vector stack accesses, and the direct calls inside it (indirect calls through the GOT are the
# bounds checks' panic paths). A kernel whose lane helpers did not inline shows them as calls.
bin=$1; pat=${2:-'skin::(linear_avx|dual_quat_avx)'}
dis=$(mktemp) || exit 1
nm -C --size-sort -S "$bin" | grep -E "$pat" | while read -r addr size _ name; do
  start=$((0x$addr)); stop=$((0x$addr + 0x$size))
  objdump -d --no-show-raw-insn -C --start-address=$start --stop-address=$stop "$bin" > "$dis"
  ins=$(grep -cE '^ +[0-9a-f]+:' "$dis")
  fp=$(grep -cE '\sv(add|sub|mul|div|sqrt)ps' "$dis")
  stack=$(grep -E '\sv[a-z0-9]+\s' "$dis" | grep -c '(%rsp)\|(%rbp)')
  calls=$(grep -E 'call' "$dis" | grep -v '\*0x' | sed 's/.*call *[0-9a-f]* *//' | sort | uniq -c | tr -s ' ' | tr '\n' ';')
  printf "%-44s size %6d ins %5d arith %4d vec-stack %4d calls:%s\n" "$name" $((0x$size)) "$ins" "$fp" "$stack" "$calls"
done
rm -f "$dis"
