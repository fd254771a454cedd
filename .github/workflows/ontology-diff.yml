# On a pull request that touches ontologies/: what the edit changes, as a comment on the pull request.
# `kcf diff --git BASE..HEAD --format markdown` lists every changed mapping row (chi_A between agent types,
# chi_S between tasks) and, collapsed, the statements added and removed (by label). It exits 0 when no
# mapping changed, 1 when one did (both are fine here: the comment says which), 2 on an error (a new
# ontology that does not load: the job fails and the log names the file and element).
name: ontology diff

on:
  pull_request:
    paths: ["ontologies/**"]

permissions:
  contents: read
  pull-requests: write

jobs:
  diff:
    runs-on: ubuntu-latest
    timeout-minutes: 15
    steps:
      - uses: actions/checkout@v4
        with:
          fetch-depth: 0  # the base revision too

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip

      - name: Install kcf
        run: pip install -e .

      - name: kcf diff
        env:
          BASE: ${{ github.event.pull_request.base.sha }}
        run: |
          set +e
          kcf diff --git "$BASE..HEAD" --format markdown > kcf-diff.md
          status=$?
          cat kcf-diff.md
          test "$status" -le 1

      - name: Comment on the pull request
        env:
          GH_TOKEN: ${{ github.token }}
          PR: ${{ github.event.pull_request.number }}
        run: gh pr comment "$PR" --body-file kcf-diff.md --edit-last || gh pr comment "$PR" --body-file kcf-diff.md
