/*
 * Table-driven "all types" feedthrough model shared by the FMI 2.0 and FMI 3.0 wrappers.
 *
 * Every variable is described by a row of VARS (generated from cosim/testing/types_fmu.py
 * into types_vars.h): value reference, type, causality, number of elements, where its
 * elements live in the value store, and for outputs the variable they echo. An output is
 * computed when it is read, from the current value of its source and the number of
 * completed doStep calls k:
 *   numbers: source + k (wrapping like the C type), Boolean: source xor (k odd),
 *   Enumeration: source, String: "<source>/<k>", Binary: source bytes followed by byte k.
 * A "guarded" input refuses every set call with Fatal: an importer that writes inputs the
 * scenario does not drive fails on it.
 */
#ifndef TYPES_CORE_H
#define TYPES_CORE_H

#include <stdint.h>
#include <stdio.h>
#include <string.h>

enum { T_F64, T_F32, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_I64, T_U64, T_BOOL, T_ENUM, T_STR, T_BIN };
enum { C_INPUT, C_OUTPUT, C_PARAMETER, C_STRUCTURAL, C_STEPS };

#define STR_MAX 128
#define BIN_MAX 64

typedef struct {
    unsigned vr;
    int type;
    int causality;
    int n;          /* elements */
    int first;      /* index of the first element in the value store */
    int src;        /* row of the echoed variable, -1 for none */
    int guarded;    /* every set call returns Fatal */
} VarInfo;

typedef struct {
    double f;
    int64_t i;       /* every integer type, Booleans and enumerations (UInt64: the same bits) */
    char s[STR_MAX];
    unsigned char b[BIN_MAX];
    size_t blen;
} Value;

#include "types_vars.h"

typedef struct {
    Value v[NELEMS];
    Value out;       /* scratch for computed outputs */
    char sbuf[NELEMS][STR_MAX + 16];
    unsigned char bbuf[NELEMS][BIN_MAX + 1];
    long steps;
    double time;
} Model;

static void model_reset(Model *m)
{
    memset(m, 0, sizeof *m);
    init_values(m->v);
}

static const VarInfo *find_var(unsigned vr)
{
    int r;
    for (r = 0; r < NVARS; r++)
        if (VARS[r].vr == vr) return &VARS[r];
    return NULL;
}

static int64_t wrap(int type, uint64_t x)
{
    switch (type) {
    case T_I8: return (int8_t)x;
    case T_U8: return (uint8_t)x;
    case T_I16: return (int16_t)x;
    case T_U16: return (uint16_t)x;
    case T_I32: return (int32_t)x;
    case T_U32: return (uint32_t)x;
    default: return (int64_t)x;
    }
}

/* Element k of variable `var` as it reads now; strings and binaries point into m's buffers. */
static const Value *model_get(Model *m, const VarInfo *var, int k, const char **str, const unsigned char **bin, size_t *blen)
{
    Value *o = &m->out;
    const Value *src;
    int slot = var->first + k;
    if (var->causality == C_STEPS) { o->i = m->steps; o->f = (double)m->steps; return o; }
    if (var->causality != C_OUTPUT || var->src < 0) {
        src = &m->v[slot];
        if (str) *str = src->s;
        if (bin) { *bin = src->b; *blen = src->blen; }
        return src;
    }
    src = &m->v[VARS[var->src].first + k];
    switch (var->type) {
    case T_F64: o->f = src->f + (double)m->steps; break;
    case T_F32: o->f = (float)(src->f + (double)m->steps); break;
    case T_BOOL: o->i = src->i ^ (m->steps & 1); break;
    case T_ENUM: o->i = src->i; break;
    case T_STR:
        snprintf(m->sbuf[slot], sizeof m->sbuf[slot], "%s/%ld", src->s, m->steps);
        if (str) *str = m->sbuf[slot];
        break;
    case T_BIN:
        memcpy(m->bbuf[slot], src->b, src->blen);
        m->bbuf[slot][src->blen] = (unsigned char)(m->steps & 0xff);
        if (bin) { *bin = m->bbuf[slot]; *blen = src->blen + 1; }
        break;
    default: o->i = wrap(var->type, (uint64_t)src->i + (uint64_t)m->steps); break;
    }
    return o;
}

/* 0 ok, 1 not settable, 2 guarded (Fatal) */
static int model_settable(const VarInfo *var)
{
    if (var->guarded) return 2;
    if (var->causality == C_INPUT || var->causality == C_PARAMETER) return 0;
    return 1;
}

#endif
