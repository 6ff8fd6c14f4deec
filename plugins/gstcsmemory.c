/* colorservo — frame memory on transparent huge pages (see gstcsmemory.h).
 *
 * This library is free software; you can redistribute it and/or modify it under the
 * terms of the GNU Library General Public License as published by the Free Software
 * Foundation; either version 2.1 of the License, or (at your option) any later version.
 *
 * A GstMemory subclass rather than gst_memory_new_wrapped (): wrapped memory belongs
 * to the system allocator (mem->allocator is "SystemMemory"), so neither a pool's
 * user nor a test could tell our frames from any other, and a copy of one (a
 * gst_buffer_make_writable on a shared frame) would land on small pages again. Here
 * mem->allocator is this allocator and copies come from it too.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <string.h>

#include "gstcsmemory.h"
#include "colorservo/common.h"

GST_DEBUG_CATEGORY_STATIC (gst_cs_memory_debug);
#define GST_CAT_DEFAULT gst_cs_memory_debug

struct _GstCsFrameAllocator
{
  GstAllocator parent;
};

typedef struct
{
  GstMemory mem;
  gpointer block;               /* from cs_frame_alloc; NULL in a share */
  guint8 *data;                 /* start of the maxsize bytes (aligned) */
} GstCsFrameMemory;

G_DEFINE_TYPE (GstCsFrameAllocator, gst_cs_frame_allocator, GST_TYPE_ALLOCATOR);

/* Memory of maxsize bytes, data aligned to align (a mask); NULL when out of memory. */
static GstCsFrameMemory *
frame_memory_new_block (GstAllocator * allocator, GstMemoryFlags flags, gsize maxsize,
    gsize align, gsize offset, gsize size)
{
  align |= gst_memory_alignment;
  /* cs_frame_alloc gives at least 64-byte alignment; a larger mask costs align
   * more bytes to move the data up to (2 MiB blocks are aligned for any sane one) */
  const gsize extra = align > 63 ? align : 0;
  if (maxsize > G_MAXSIZE - extra)
    return NULL;
  gpointer block = cs_frame_alloc (maxsize + extra, NULL);
  if (!block)
    return NULL;
  guint8 *data = block;
  const gsize mis = (guintptr) data & align;
  if (mis)
    data += align + 1 - mis;
  GstCsFrameMemory *m = g_new (GstCsFrameMemory, 1);
  m->block = block;
  m->data = data;
  /* cs_frame_alloc zeroes the block: ZERO_PREFIXED and ZERO_PADDED hold */
  gst_memory_init (GST_MEMORY_CAST (m), flags, allocator, NULL, maxsize, align, offset,
      size);
  return m;
}

static GstMemory *
gst_cs_frame_allocator_alloc (GstAllocator * allocator, gsize size,
    GstAllocationParams * params)
{
  if (size > G_MAXSIZE - params->prefix - params->padding)
    return NULL;
  const gsize maxsize = params->prefix + size + params->padding;
  GstCsFrameMemory *m = frame_memory_new_block (allocator, params->flags, maxsize,
      params->align, params->prefix, size);
  if (!m) {
    GST_WARNING_OBJECT (allocator, "could not allocate %" G_GSIZE_FORMAT " bytes",
        maxsize);
    return NULL;
  }
  return GST_MEMORY_CAST (m);
}

static void
gst_cs_frame_allocator_free (GstAllocator * allocator, GstMemory * mem)
{
  GstCsFrameMemory *m = (GstCsFrameMemory *) mem;
  (void) allocator;
  cs_frame_free (m->block);     /* NULL for a share: the parent owns the block */
  g_free (m);
}

static gpointer
frame_memory_map (GstMemory * mem, gsize maxsize, GstMapFlags flags)
{
  (void) maxsize;
  (void) flags;
  return ((GstCsFrameMemory *) mem)->data;
}

static void
frame_memory_unmap (GstMemory * mem)
{
  (void) mem;
}

static GstMemory *
frame_memory_share (GstMemory * mem, gssize offset, gssize size)
{
  GstCsFrameMemory *m = (GstCsFrameMemory *) mem;
  GstMemory *parent = mem->parent ? mem->parent : mem;
  if (size == -1)
    size = mem->size - offset;
  GstCsFrameMemory *sub = g_new (GstCsFrameMemory, 1);
  sub->block = NULL;
  sub->data = m->data;
  /* a share is always read-only */
  gst_memory_init (GST_MEMORY_CAST (sub),
      GST_MINI_OBJECT_FLAGS (parent) | GST_MINI_OBJECT_FLAG_LOCK_READONLY,
      mem->allocator, parent, mem->maxsize, mem->align, mem->offset + offset, size);
  return GST_MEMORY_CAST (sub);
}

static GstMemory *
frame_memory_copy (GstMemory * mem, gssize offset, gssize size)
{
  GstCsFrameMemory *m = (GstCsFrameMemory *) mem;
  if (size == -1)
    size = mem->size > (gsize) offset ? mem->size - offset : 0;
  GstCsFrameMemory *c = frame_memory_new_block (mem->allocator, 0, mem->maxsize,
      mem->align, mem->offset + offset, size);
  if (!c)
    return NULL;
  memcpy (c->data, m->data, mem->maxsize);
  return GST_MEMORY_CAST (c);
}

static gboolean
frame_memory_is_span (GstMemory * mem1, GstMemory * mem2, gsize * offset)
{
  GstCsFrameMemory *a = (GstCsFrameMemory *) mem1, *b = (GstCsFrameMemory *) mem2;
  if (offset && mem1->parent)
    *offset = mem1->offset - mem1->parent->offset;
  /* same parent (checked by the caller): contiguous when mem2 starts where mem1 ends */
  return a->data + mem1->offset + mem1->size == b->data + mem2->offset;
}

static void
gst_cs_frame_allocator_class_init (GstCsFrameAllocatorClass * klass)
{
  GstAllocatorClass *alloc_class = GST_ALLOCATOR_CLASS (klass);
  alloc_class->alloc = gst_cs_frame_allocator_alloc;
  alloc_class->free = gst_cs_frame_allocator_free;
  GST_DEBUG_CATEGORY_INIT (gst_cs_memory_debug, "csmemory", 0,
      "colorservo frame memory (huge pages)");
}

static void
gst_cs_frame_allocator_init (GstCsFrameAllocator * self)
{
  GstAllocator *a = GST_ALLOCATOR (self);
  a->mem_type = GST_CS_FRAME_MEMORY_TYPE;
  a->mem_map = frame_memory_map;
  a->mem_unmap = frame_memory_unmap;
  a->mem_share = frame_memory_share;
  a->mem_copy = frame_memory_copy;
  a->mem_is_span = frame_memory_is_span;
}

GstAllocator *
gst_cs_frame_allocator_get (void)
{
  static GstAllocator *instance;
  if (g_once_init_enter (&instance)) {
    GstAllocator *a = g_object_new (GST_TYPE_CS_FRAME_ALLOCATOR, "name",
        GST_CS_FRAME_ALLOCATOR_NAME, NULL);
    gst_object_ref_sink (a);
    /* process-wide, never freed; the registry keeps its own reference */
    GST_OBJECT_FLAG_SET (a, GST_OBJECT_FLAG_MAY_BE_LEAKED);
    gst_allocator_register (GST_CS_FRAME_ALLOCATOR_NAME, gst_object_ref (a));
    g_once_init_leave (&instance, a);
  }
  return gst_object_ref (instance);
}

gboolean
gst_cs_is_frame_memory (GstMemory * mem)
{
  return mem && mem->allocator && GST_IS_CS_FRAME_ALLOCATOR (mem->allocator);
}
