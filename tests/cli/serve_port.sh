# SPDX-License-Identifier: Apache-2.0
# Shared by the tests and the benchmark that start `apprentice serve --port 0`.
# serve_port FILE...: waits up to 10 s for the server's start line
# ("listening http=ADDR:PORT tcp=...") in FILEs and prints PORT; prints
# nothing when it did not come.
serve_port() {
  local port="" _
  for _ in $(seq 100); do
    port=$(grep -ho 'listening http=[0-9.]*:[0-9]*' "$@" 2>/dev/null | sed 's/.*://' | head -1 || true)
    [[ -n $port ]] && break
    sleep 0.1
  done
  echo "$port"
}

# expect_refused_model APPRENTICE SOURCE URL KIND: `apprentice stream SOURCE
# --KIND nope` (KIND predictor or recognizer) exits 1, reporting the server's
# refusal of the unknown model by name; then --KIND with --object exits 2
# (test_lib.sh's expect_exit and contains).
expect_refused_model() {
  local A="$1" source="$2" url="$3" kind="$4"
  expect_exit 1 "stream --$kind of an unknown $kind" -- "$A" stream "$source" --to "$url" \
    "--$kind" nope --timeout 5
  contains "$WORK/out" 'the server refused the session' "the refusal is reported"
  contains "$WORK/out" "no $kind \"nope\"" "the refusal names the $kind"
  expect_exit 2 "stream --$kind with --object" -- "$A" stream "$source" --to "$url" \
    "--$kind" nope --object x
}
