#version 460
// Test only (tests/tests/timeouts.rs): a deliberately long dispatch. Every invocation runs
// `outer * inner` rounds of a recurrence in which each round loads a table entry chosen by the
// previous one (`x = table[x mod 256] ^ (x * 2654435761 + j)`), so no compiler can shorten the
// chain, and writes the result to `data[256]` (all invocations write the same value). llvmpipe
// stops every loop nest after 65535 rounds (gallivm's loop limiter), so the test makes the
// dispatch long with many workgroups as well as many rounds.
layout(local_size_x = 64) in;

layout(push_constant) uniform Push {
    uint outer;
    uint inner;
} push;

layout(std430, binding = 0) buffer Data { uint data[]; };

void main() {
    uint x = 0u;
    for (uint i = 0u; i < push.outer; ++i) {
        for (uint j = 0u; j < push.inner; ++j) {
            x = data[x & 255u] ^ (x * 2654435761u + j);
        }
    }
    data[256] = x;
}
